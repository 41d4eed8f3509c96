"""Names vulture reports as unused that are used: read by users of the library, by the language
or by another library, or fields of records. Read by tests/test_architecture.py::test_no_dead_code
(vulture counts every name used here as used)."""
# ruff: noqa
# flake8: noqa
_ = None

# PEP 562 module attributes (called by the import system and dir())
_.__getattr__
_.__dir__

# solve_ivp reads an event function's ``terminal`` attribute
_.terminal
# NumPy array flags set to make a view read-only
_.writeable

# record fields and public properties of the library API (see their classes' docstrings)
_.latch_time                                    # fdst.estimates: a rigid hinge's swing
_.A4, _.A5, _.A6, _.A7, _.A8                    # fdst.scenario: the petals' tables
_.wall_time                                     # fdst.stream.RunSummary
_.ply_thicknesses, _.ply_Q                      # laminate.Laminate
_.has_strengths                                 # materials.Material
_.chart_nodes_where                             # mesh.ShellMesh
_.pixel                                         # optics.PupilGrid
_.gram                                          # optics.ZernikeFit
_.bullets                                       # report.document.Document
_.interpolate                                   # verify.references: reference curves
_.boundary_conditions, _.loading, _.reported, _.alternatives, _.provenance, _.notes   # references
_.potential_energy, _.n_coordinates, _.node_dofs    # mbs: Results, System, bodies
_.is_length, _.angle_used, _.inv_scale, _.vec_first  # mbs: constraint, force and kinematics records
_.factorizations, _.final_state                 # solvers.record: IntegrationRecord fields
