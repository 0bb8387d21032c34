"""Baselines the benches time kds against: what a speed-minded user would write instead.

- :mod:`.model_constants`: the vehicle's derived constants packed into one float array (the
  layout the Numba and C ports share).
- :mod:`.numba_model`: a Numba ``@njit`` port of the nonlinear right-hand side, its analytic
  Jacobian, the RK4 loop and a ``prange`` batch (optional: needs ``pip install ".[bench]"``).
- :mod:`.c_model`: the same RHS and RK4 loop in plain C, compiled with gcc at bench time.
- :mod:`.numpy_freq`: the NumPy eigen-decomposition baselines of the frequency-domain jobs.
- :mod:`.numba_ride`: the Monte-Carlo ride with NumPy FFT roads and a modal FOH step in a Numba
  ``prange`` (optional, as numba_model).
- :mod:`.work_precision`: rows (error in peak roll, error in RMS acceleration, wall time) of
  the Numba RK4 and SciPy LSODA / Radau against a tight DOP853 (or Richardson RK4) reference.
- :mod:`.timing`: min and median of repeated calls.

Run the benches from the repository root (``python benches/bench_simulate.py``): the scripts
import this package from their own folder.
"""
