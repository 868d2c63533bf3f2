# billion laughs: stopped while composing, before anything expands it
# expect: 9:6: <root>: expands to more than 100000 values through its aliases
lol:
  a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]
  b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]
  c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]
  d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]
  e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]
  f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]
  g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]
  h: &h [*g, *g, *g, *g, *g, *g, *g, *g, *g]
  i: &i [*h, *h, *h, *h, *h, *h, *h, *h, *h]
name: m
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions:
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
        sonql:
          alpha: 0.1
          gamma: 0.9
          epsilon: 0.3
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
