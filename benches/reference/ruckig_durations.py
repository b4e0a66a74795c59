"""Compares orbitrig's time-synchronised durations with Ruckig's on random 6-DOF cases: builds
the cases, runs them through `target/release/orbitrig otg --batch` (build it first with
`cargo build --release`) and through Ruckig (`pip install ruckig`, reference only), and prints the
largest relative difference of the durations and the cases either side could not calculate.
Run: `python3 benches/reference/ruckig_durations.py 200000` (moderate limits, like
benches/otg.rs) or `... 100000 extreme` (limits over four to five decades)."""
import json, random, subprocess, sys
from ruckig import InputParameter, Ruckig, Trajectory, Result
random.seed(7)
N = int(sys.argv[1]); extreme = len(sys.argv) > 2
cases = []
for _ in range(N):
    c = {k: [] for k in ["current_position","current_velocity","current_acceleration","target_position","target_velocity","target_acceleration","max_velocity","max_acceleration","max_jerk"]}
    for i in range(6):
        if extreme:
            lg = lambda lo, hi: 10 ** random.uniform(lo, hi)
            vm, am, jm = lg(-2, 2), lg(-2, 2), lg(-2, 3)
        else:
            vm, am, jm = random.uniform(0.5, 3), random.uniform(1, 5), random.uniform(2, 20)
        cap = min(am, (2*jm*vm) ** 0.5 * 0.999)
        for pre in ["current", "target"]:
            a = random.uniform(-cap, cap); lim = vm - a*a/(2*jm); v = random.uniform(-lim, lim)
            c[pre + "_velocity"].append(v); c[pre + "_acceleration"].append(a)
        c["current_position"].append(random.uniform(-2, 2)); c["target_position"].append(random.uniform(-2, 2))
        c["max_velocity"].append(vm); c["max_acceleration"].append(am); c["max_jerk"].append(jm)
    cases.append(c)
out = subprocess.run(["target/release/orbitrig", "otg", "--batch"], input="\n".join(json.dumps(c) for c in cases) + "\n", capture_output=True, text=True).stdout.splitlines()
otg = Ruckig(6); traj = Trajectory(6)
worst = 0; bad = 0; errs = 0; faster = 0; slower = 0; rk_err = 0; ours_ok_when_rk_fails = 0; ours_sync_when_rk_fails = 0; diffs = []
end_err = 0.0
unsync = 0
for c, line in zip(cases, out):
    o0 = json.loads(line)
    unsync += o0.get("synchronized") is False
    # An unsynchronised trajectory's DOFs arrive at their own times (and move on at the target
    # velocity): only a synchronised one ends at the target state at its duration.
    if o0.get("synchronized"):
        end_err = max(end_err, max(abs(a - b) for a, b in zip(o0["final_position"], c["target_position"])),
                      max(abs(a - b) for a, b in zip(o0["final_velocity"], c["target_velocity"])))
    inp = InputParameter(6)
    for k, v in c.items(): setattr(inp, k, v)
    o = json.loads(line)
    try:
        r = otg.calculate(inp, traj)
    except Exception:
        rk_err += 1; ours_ok_when_rk_fails += "duration_s" in o; ours_sync_when_rk_fails += bool(o.get("synchronized")); continue
    if "duration_s" not in o or r != Result.Working: errs += 1; continue
    d = (o["duration_s"] - traj.duration) / traj.duration
    worst = max(worst, abs(d)); diffs.append(abs(d))
    if d > 1e-6: slower += 1
    if d < -1e-6: faster += 1
print(f"{N} cases ({'extreme' if extreme else 'moderate'}): max rel. duration difference {worst:.2e}; orbitrig slower by >1e-6: {slower}, faster: {faster}; errors/mismatch: {errs}; Ruckig errors {rk_err} (orbitrig has a profile in {ours_ok_when_rk_fails}, time-synchronised in {ours_sync_when_rk_fails}); rel. diff > 1e-9 in {sum(x > 1e-9 for x in diffs)}; orbitrig unsynchronised {unsync}, largest final position/velocity error of the synchronised {end_err:.1e}")
