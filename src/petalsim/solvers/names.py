"""Names the solvers are chosen by, importable without SciPy (scenario validation needs them)."""

#: the linear solvers by name ("auto": PARDISO when installed, else SuperLU)
LINEAR_SOLVERS = ("auto", "superlu", "pardiso")
