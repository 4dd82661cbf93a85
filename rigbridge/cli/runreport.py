"""What a command prints after driving a rig: timing, the guard's interventions, tracking."""

from __future__ import annotations

from rigbridge.rig import Rig, RunStats


def print_summary(rig: Rig, stats: RunStats, seconds: float) -> None:
    period_ms = 1000.0 / rig.rate_hz
    print(f"{stats.ticks} ticks at {rig.rate_hz:g} Hz in {seconds:.2f} s; overruns {stats.overruns}, "
          f"missed ticks {stats.missed}, worst lateness {stats.worst_late_s * 1000:.2f} ms (period "
          f"{period_ms:.2f} ms)")
    if stats.watchdog_trips:
        print(f"watchdog trips {stats.watchdog_trips}: a pause stopped the servos; each was cleared and the run "
              "resumed from where the joints stopped (see the warnings above)")
    interventions = rig.guard.summary()
    print(f"guard: {sum(rig.guard.counts.values())} interventions" + (":" if interventions else ""))
    for line in interventions:
        print(f"  {line}")
    tracking = stats.tracking()
    if tracking:
        print("tracking error (measured - sent):")
        width = max(len(n) for n in tracking)
        for name, (rms, worst) in tracking.items():
            unit = rig.body.dof(name).unit
            print(f"  {name:<{width}}  rms {rms:6.2f} {unit}  max {worst:6.2f} {unit}")
