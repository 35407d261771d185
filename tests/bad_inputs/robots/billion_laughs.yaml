# aliases that expand to 9**10 strings
name: t
x0: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]
b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]
c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]
d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]
e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]
f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]
g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]
h: &h [*g, *g, *g, *g, *g, *g, *g, *g, *g]
i: &i [*h, *h, *h, *h, *h, *h, *h, *h, *h]
j: &j [*i, *i, *i, *i, *i, *i, *i, *i, *i]
convention: dh
units: {length: mm, angle: deg}
joints:
  - {type: revolute, d: 615, theta: 0, a: 0, alpha: -90, limits: [-180, 180]}
  - {type: revolute, d: 0, theta: -90, a: 705, alpha: 0, limits: [-100, 110]}
  - {type: revolute, d: 0, theta: 0, a: 135, alpha: -90, limits: [-60, 60]}
  - {type: revolute, d: 755, theta: 0, a: 0, alpha: 90, limits: [-180, 180]}
  - {type: revolute, d: 0, theta: 180, a: 0, alpha: 90, limits: [-120, 120]}
  - {type: revolute, d: 85, theta: 0, a: 0, alpha: 90, limits: [-180, 180]}
