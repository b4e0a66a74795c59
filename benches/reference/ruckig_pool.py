"""Times Ruckig (the C++ library through its Python bindings, `pip install ruckig`) on the same
pool of 256 random 6-DOF cases as `benches/otg.rs` (same xorshift generator, seed 42, same case
distribution), to put our figures next to the reference on this machine. Only the
`calculate` calls are timed; inputs are built beforehand. Reference only: orbitrig does not use
Ruckig. Run: `python3 benches/reference/ruckig_pool.py`."""
import time
from ruckig import InputParameter, Ruckig, Trajectory, Result

MASK = (1 << 64) - 1


class Rng:
    def __init__(self, seed):
        self.s = seed

    def f(self):
        s = self.s
        s ^= (s << 13) & MASK
        s ^= s >> 7
        s ^= (s << 17) & MASK
        self.s = s
        return (s >> 11) / float(1 << 53)

    def r(self, lo, hi):
        return lo + (hi - lo) * self.f()


def case(rng):
    inp = InputParameter(6)
    cp, cv, ca, tp, tv, ta, vm_, am_, jm_ = ([0.0] * 6 for _ in range(9))
    for i in range(6):
        vm, am, jm = rng.r(0.5, 3.0), rng.r(1.0, 5.0), rng.r(2.0, 20.0)
        vm_[i], am_[i], jm_[i] = vm, am, jm
        cap = min(am, (2.0 * jm * vm) ** 0.5 * 0.999)
        for v, a in ((cv, ca), (tv, ta)):
            a[i] = rng.r(-cap, cap)
            lim = vm - a[i] * a[i] / (2.0 * jm)
            v[i] = rng.r(-lim, lim)
        cp[i] = rng.r(-2.0, 2.0)
        tp[i] = rng.r(-2.0, 2.0)
    (inp.current_position, inp.current_velocity, inp.current_acceleration) = (cp, cv, ca)
    (inp.target_position, inp.target_velocity, inp.target_acceleration) = (tp, tv, ta)
    (inp.max_velocity, inp.max_acceleration, inp.max_jerk) = (vm_, am_, jm_)
    return inp


def main():
    rng = Rng(42)
    pool = [case(rng) for _ in range(256)]
    otg = Ruckig(6)
    traj = Trajectory(6)
    ok = 0
    total_s = 0.0
    for inp in pool:
        ok += otg.calculate(inp, traj) == Result.Working
        total_s += traj.duration
    # The cost of a bound call that does no work, to subtract.
    empty = Trajectory(6)
    t0 = time.perf_counter_ns()
    for _ in range(20):
        for _ in pool:
            empty.duration
    call_ns = (time.perf_counter_ns() - t0) / (20 * len(pool))
    best = float("inf")
    for _ in range(20):
        t0 = time.perf_counter_ns()
        for inp in pool:
            otg.calculate(inp, traj)
        best = min(best, (time.perf_counter_ns() - t0) / len(pool))
    # benches/otg.rs prints the same sum for orbitrig's trajectories.
    print(f"ruckig: sum of the synchronised durations over the pool {total_s:.9f} s")
    print(f"ruckig: {ok}/{len(pool)} cases calculated; best mean over the pool of 20 passes "
          f"{best / 1000:.2f} us per calculate (a no-op bound call costs {call_ns / 1000:.2f} us)")


main()
