# a task's operator command with no teleoperation behavior among the task's behaviors
# expect: 32:22: tasks.1.events.0.teleoperate: no teleoperation behavior runs in this task (teleoperation is not among its behaviors): add it there, or the command is never carried out
name: teleop_not_in_task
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
  teleoperation: {type: teleoperation}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, teleoperation, target_following, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
  - name: push
    behaviors: [wall_avoidance, target_following, target_recovery]
    events:
      - teleoperate: {at: 0.0, duration: 4.0, action: {yaw: 0.8}}
    until: [{duration: 4.0}]
