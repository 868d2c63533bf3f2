# a task that only a timeout ends always fails (a timeout is a failure)
# warn: 23:14: tasks.0.timeout: task 'learn_yaw' has no 'until' conditions, so only its timeout ends it, and a timeout fails it: for a task that lasts a while, 'until: [{duration: 120}]'
name: timeout_only
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions: [{variable: f_y, interval: [-0.2, 0.2], reward: 1}]
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
priority: [target_following]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    timeout: 120
