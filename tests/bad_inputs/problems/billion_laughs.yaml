name: corpus-good
robot: ../good/robot.yaml
measure: position
true_errors:
  values: {d1: 0.5, theta2: 0.1, a3: 0.2}
calibration: {count: 30, sampler: uniform, seed: 1}
validation: {count: 10, seed: 2}
noise:
  measurement: {distribution: uniform, half_width: 0.1, unit: mm}
grid:
  - {formulation: reduced, solver: gauss-newton}
iterations: 10
trials: 2
seed: 1
reference:
  x0: &a ["q", "q", "q", "q", "q", "q", "q", "q", "q"]
  x1: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]
  x2: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]
  x3: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]
  x4: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]
  x5: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]
  x6: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]
  x7: &h [*g, *g, *g, *g, *g, *g, *g, *g, *g]
  x8: &i [*h, *h, *h, *h, *h, *h, *h, *h, *h]
  x9: &j [*i, *i, *i, *i, *i, *i, *i, *i, *i]
