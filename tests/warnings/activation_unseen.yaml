# a learned DOF reading the camera acts when the target is in view; 'always' makes it act
# without a state (and its recovery never acts); on a state of other sensors it is fine
# warn: 15:24: behaviors.target_following.activation.when: 'always', and DOF(s) yaw read the camera's view of the target: active (1) while the target is out of view, when they have no state and propose nothing: the behaviors below it get no share of the action (activation: {when: target_seen}, as in the papers)
# warn: 23:24: behaviors.searching.activation.when: 'target_lost', and DOF(s) x read the camera's view of the target: active only while the target is out of view: they never have a state, and never act or learn (activation: {when: target_seen}, as in the papers)
name: activation_unseen
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  target_following:
    type: sonql
    activation: {when: always}
    dofs:
      yaw:
        state: [f_y, df_y]
        reward: {regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]}
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  searching:
    type: sonql
    activation: {when: target_lost}
    dofs:
      x:
        state: [wall_distance]
        reward: {regions: [{variable: f_x, interval: [0.1, 0.4], reward: 1}]}
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  keep_off:
    type: sonql
    activation: {when: always}
    dofs:
      x:
        state: [wall_distance]
        reward: {regions: [{variable: wall_distance, interval: [0.5, 1.0], reward: 1}]}
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [keep_off, target_following, searching, target_recovery]
tasks:
  - name: learn
    learn: [target_following.yaw, searching.x, keep_off.x]
    until: [{duration: 10}]
