# a task expects mean rewards of DOFs that earn none there, more than they can earn, or
# a wall distance no point of the tank has
# expect: 39:33: tasks.0.expect.mean_reward.target_following.yaw: 'target_following.yaw' is idle in this task: it proposes nothing, so its rewards say nothing of the task
# expect: 39:41: tasks.0.expect.mean_reward.target_following.x: the mean reward can never reach the bar 1.5: 'target_following.x' earns at most 1
# expect: 40:29: tasks.0.expect.mean_reward.wall_avoidance.x: 'wall_avoidance' is a repulsion behavior: only sonql behaviors learn
# expect: 41:26: tasks.0.expect.min_wall_distance: can never be met: the hull is at most 2.075 m from the wall of this tank (at its center)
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
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
      x:
        state: [f_x, df_x]
        reward:
          regions:
            - {variable: f_x, interval: [0.1, 0.4], reward: 1}
        sonql: {alpha: 0.1, gamma: 0.9, epsilon: 0.3}
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_following, target_recovery]
tasks:
  - name: hold
    idle: [target_following.yaw]
    until: [{duration: 10}]
    expect:
      mean_reward:
        target_following: {yaw: 0.7, x: 1.5}
        wall_avoidance: {x: 0}
      min_wall_distance: 2.1
