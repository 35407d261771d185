"""The built-in back ends: registry name -> module (imported on first use by :mod:`.registry`;
listed here without importing anything, for the command line's help)."""

BUILTIN = {
    "paper": "optcal.solvers.paper",
    "gauss-newton": "optcal.solvers.gauss_newton",
    "levenberg-marquardt": "optcal.solvers.levenberg_marquardt",
    "scipy": "optcal.solvers.scipy_ls",
    "ipopt": "optcal.solvers.ipopt",
    "sqp": "optcal.solvers.sqp",
    "cvxpy": "optcal.solvers.cvxpy_scp",
    "clarabel": "optcal.solvers.clarabel_qp",
}
