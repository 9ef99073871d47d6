# Unit tests: analytic ground truth and finite-difference checks (label `unit`).
gpa_add_tests(unit gpa_server)
