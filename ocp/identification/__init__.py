"""Parameter identification: a vehicle's and a suspension's own parameters from measurements.

* :mod:`.estimation` and :mod:`.handling`: multiple-shooting estimation of model parameters from
  manoeuvre time histories (cornering stiffnesses, yaw inertia, CG height, roll stiffness, tyre
  scaling factors), with standard deviations and an identifiability (rank) test;
* :mod:`.rig`: suspension derivatives from SPMD-style rig sweeps, with confidence intervals, written
  as the derivative table Maalej's Model B reads;
* :mod:`.base_parameters`, :mod:`.linear`, :mod:`.excitation`: identification of models linear in
  their parameters (K phi = y): base parameters (SVD, QR with column pivoting, elimination of
  low-contribution parameters), weighted least squares, periodic excitation trajectories.
"""
