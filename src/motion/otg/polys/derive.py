import os
import sympy as sp
v0,a0,dp,vf,af,j,am,T=sp.symbols('v0 a0 dp vf af j am t',real=True)
j1,j2,A1,A2=sp.symbols('j1 j2 am1 am2',real=True)
x,y,h1,h2,a5=sp.symbols('x y h1 h2 a5',real=True)
def run(phases):
    p,v,a=sp.Integer(0),v0,a0
    for (jk,t) in phases:
        p=p+v*t+a*t**2/2+jk*t**3/6; v=v+a*t+jk*t**2/2; a=a+jk*t
    return sp.expand(p),sp.expand(v),sp.expand(a)
out=[]
def clear(e):
    return sp.expand(sp.numer(sp.together(sp.expand(e))))
def emit_poly(name,args,poly_expr,var=x):
    P=sp.Poly(poly_expr,var); d=P.degree(); cs=P.all_coeffs()[::-1]  # ascending
    cs=cs+[0]*(7-len(cs))
    rep,red=sp.cse([sp.factor_terms(c) for c in cs])
    s=f"#[inline]\npub fn {name}({', '.join(a+': f64' for a in args)}) -> [f64; 7] {{\n"
    for (k,e) in rep: s+=f"    let {k} = {sp.ccode(e)};\n"
    s+="    ["+", ".join(sp.ccode(e) for e in red)+"]\n}\n"
    print(name,'deg',d,'ops',sp.count_ops(red)+sum(sp.count_ops(e) for _,e in rep))
    out.append(s)
def emit_rem(name,args,pe,ve):
    r=sp.rem(sp.Poly(pe,y),sp.Poly(ve,y)).as_expr()
    R=sp.Poly(r,y); assert R.degree()<=1, R.degree()
    cs=R.all_coeffs()[::-1]; cs=cs+[0]*(2-len(cs))
    rep,red=sp.cse([sp.expand(c) for c in cs])
    s=f"/// (P, Q) with P + Q y = 0 for the second unknown y.\n#[inline]\npub fn {name}({', '.join(a+': f64' for a in args)}) -> (f64, f64) {{\n"
    for (k,e) in rep: s+=f"    let {k} = {sp.ccode(e)};\n"
    s+="    ("+", ".join(sp.ccode(e) for e in red)+")\n}\n"
    out.append(s)
def resfam(name,args,phases,extra_sub=None):
    p,v,a=run(phases)
    assert sp.simplify(a-af)==0, name
    pe=clear(p-dp); ve=clear(v-vf)
    r=sp.resultant(sp.Poly(pe,y),sp.Poly(ve,y)).as_expr()
    emit_poly('poly_'+name,args+['x'] and args,sp.expand(r))
    # Where the velocity condition is linear in y, the remainder has no y term: y comes from
    # the velocity condition itself (written out in step2.rs for s2_udud_none).
    if sp.Poly(ve,y).degree()>1:
        emit_rem('rem_'+name,args+['x'],pe,ve)
base=['v0','a0','dp','vf','af','j']
# step 1
resfam('s1_none',base,[(j,(x-a0)/j),(-j,(x-y)/j),(j,(af-y)/j)])
p,v,a=run([(j,(am-a0)/j),(0,h1),(-j,(am-x)/j),(j,(af-x)/j)])
h=sp.solve(v-vf,h1)[0]; print('h1 acc0 =',h); emit_poly('poly_s1_acc0',base+['am'],clear(p.subs(h1,h)-dp))
p,v,a=run([(j,(x-a0)/j),(-j,(x+am)/j),(0,h2),(j,(af+am)/j)])
h=sp.solve(v-vf,h2)[0]; print('h2 acc1 =',h); emit_poly('poly_s1_acc1',base+['am'],clear(p.subs(h2,h)-dp))
p,v,a=run([(j,(am-a0)/j),(0,x+h1),(-j,2*am/j),(0,x),(j,(af+am)/j)])
h=sp.solve(v-vf,h1)[0]; print('acc0acc1 h1-h2 =',h); emit_poly('poly_s1_acc0_acc1',base+['am'],clear(p.subs(h1,h)-dp))
# step 2 UDUD
bt=base+['t']
ph=[(j,(x-a0)/j),(-j,(x-y)/j),(j,(a5-y)/j),(-j,(a5-af)/j)]
s=sp.solve(sum(t for _,t in ph)-T,a5)[0]; print('udud none a5=',s)
resfam('s2_udud_none',bt,[(jk,tt.subs(a5,s)) for jk,tt in ph])
ph=[(j,(am-a0)/j),(0,h1),(-j,(am-x)/j),(j,(y-x)/j),(-j,(y-af)/j)]
s=sp.solve(sum(t for _,t in ph)-T,h1)[0]; print('udud acc0 h1=',s)
resfam('s2_udud_acc0',bt+['am'],[(jk,tt.subs(h1,s)) for jk,tt in ph])
ph=[(j,(y-a0)/j),(-j,(y-x)/j),(j,(am-x)/j),(0,h2),(-j,(am-af)/j)]
s=sp.solve(sum(t for _,t in ph)-T,h2)[0]; print('udud acc1 h2=',s)
resfam('s2_udud_acc1',bt+['am'],[(jk,tt.subs(h2,s)) for jk,tt in ph])
# step 2 cruise families: H1 (v0,a0)->(vc,0) first jerk j1, H2 (vc,0)->(vf,af) first jerk j2; t4 from T
c=['v0','a0','dp','vf','af','j1','j2','t']
t4=sp.symbols('t4')
def cruise(name,args,ph,solve_for):
    s=sp.solve(sum(tt for _,tt in ph)-T,t4)[0]
    ph2=[(jk,tt.subs(t4,s)) for jk,tt in ph]
    if solve_for is None:
        resfam(name,args,ph2); return
    p,v,a=run(ph2); assert sp.simplify(a-af)==0
    hs=sp.solve(v-vf,solve_for)[0]; print(name,solve_for,'=',hs)
    emit_poly('poly_'+name,args,clear(p.subs(solve_for,hs)-dp))
cruise('s2_cr_nn',c,[(j1,(x-a0)/j1),(-j1,x/j1),(0,t4),(j2,y/j2),(-j2,(y-af)/j2)],None)
cruise('s2_cr_hn',c+['am1'],[(j1,(A1-a0)/j1),(0,h1),(-j1,A1/j1),(0,t4),(j2,x/j2),(-j2,(x-af)/j2)],h1)
cruise('s2_cr_nh',c+['am2'],[(j1,(x-a0)/j1),(-j1,x/j1),(0,t4),(j2,A2/j2),(0,h2),(-j2,(A2-af)/j2)],h2)
cruise('s2_cr_hh',c+['am1','am2'],[(j1,(A1-a0)/j1),(0,x),(-j1,A1/j1),(0,t4),(j2,A2/j2),(0,h2),(-j2,(A2-af)/j2)],h2)
open(os.path.join(os.path.dirname(os.path.abspath(__file__)),'polys.rs'),"w").write("".join(out))
import re
src=open(os.path.join(os.path.dirname(os.path.abspath(__file__)),'polys.rs')).read()
src=re.sub(r'pow\((\w+), (\d+)\)', r'\1.powi(\2)', src)
assert 'pow(' not in src
src=re.sub(r'(?<![\w.])(\d+)(?![\w.])', r'\1.0', src)
src=src.replace('[f64; 7.0]','[f64; 7]'); src=re.sub(r'powi\((\d+)\.0\)', r'powi(\1)', src)
open(os.path.join(os.path.dirname(os.path.abspath(__file__)),'polys.rs'),'w').write(src)
