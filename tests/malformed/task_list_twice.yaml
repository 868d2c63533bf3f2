# a behavior and a DOF listed twice in a task's lists
# expect: 26:68: tasks.0.behaviors.3: 'target_following' is already in this list
# expect: 27:35: tasks.0.learn.1: 'target_following.yaw' is already in this list
name: task_list_twice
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
    activation: {when: target_seen}
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: learn_yaw
    behaviors: [wall_avoidance, target_following, target_recovery, target_following]
    learn: [target_following.yaw, target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
