"""Simulators of calibration flights, for the sample projects, the tests and the benchmarks.

- :mod:`.block`: a block of strips with its AT and per-image GPS/IMU navigation, the
  truth (boresight, lever arms, GNSS shifts, noise, gross errors) and the writers of
  the files.
- :mod:`.system_effects`: the system-calibration effects (lever-arm error, GNSS shift
  and drift, camera-constant error) applied to a simulated block.
- :mod:`.trajectory`: a continuous trajectory (SBET or text) with exposure events.

Nothing in the engine imports them.
"""
