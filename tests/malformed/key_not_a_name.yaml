# keys that YAML 1.1 reads as null, a boolean or a number, each where it stands
# expect: 7:1: <root>: the key '~' reads as nothing (null), not as a name
# expect: 9:54: world.tank: the key 'off' reads as the boolean false, not as a name (YAML 1.1: on/off/yes/no are booleans, ~ is null): quote it if it is one
# expect: 14:3: behaviors: the key '1.5' reads as the number 1.5
name: keys
vehicle: uris
~: 3
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2, off: 5}
  hold_depth: 0.6
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  1.5: x
priority: [wall_avoidance]
tasks:
  - {name: t, until: [{duration: 1}]}
