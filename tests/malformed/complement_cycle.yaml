# recoveries that are each other's complement: none has an activation to take the
# complement of (the run refused it; validate passed it)
# expect: 11:38: behaviors.a.complement_of: the complements go round in a cycle, a -> b -> c -> a: one of them needs an activation of its own
name: cycle
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  target: {position: [1.0, 0.0, 0.6]}
behaviors:
  a: {type: recovery, complement_of: b}
  b: {type: recovery, complement_of: c}
  c: {type: recovery, complement_of: a}
priority: [a, b, c]
tasks:
  - name: t
    until: [{duration: 3}]
