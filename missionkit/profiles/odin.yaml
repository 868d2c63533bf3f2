# yaml-language-server: $schema=../../schemas/profile.schema.json
#
# ODIN, Autonomous Systems Laboratory, University of Hawaii: the first vehicle of the 000
# paper (Table I, Figs. 9-14), URIS's larger sister.
#
# [paper] = stated in /work/shared/papers/000. [assumed] = no paper gives it; the
# reasoning is next to the number.
# Constants used below: fresh pool water rho = 1000 kg/m^3, g = 9.81 m/s^2.
# Hull sphere, r = 0.315 m: volume 0.1309 m^3, displaced water 130.9 kg, frontal area
# pi r^2 = 0.312 m^2.
name: odin
description: >-
  ODIN (University of Hawaii): spherical hull, 8 thrusters (4 horizontal, 4 vertical),
  holonomic in surge, sway, heave and yaw.
geometry:
  shape: sphere
  # [assumed] 000 only says "sphere shaped"; 0.63 m is ODIN-III's published hull size.
  diameter: 0.63

# [paper] ODIN is holonomic; the tracking behavior learns X, Y and Z (000 Table I); yaw is
# controllable as well (6-DOF vehicle, 000 sec. IV). Action-vector order.
dofs: [x, y, z, yaw]

# [assumed] the velocity of a normalized action of 1: like URIS's, a pool vehicle moving
# slowly (000: "the vehicle motion is relatively slow"), well under the ~1 m/s top speed.
max_velocity:
  x: 0.4                    # m/s
  y: 0.4                    # m/s
  z: 0.25                   # m/s
  yaw: 0.5                  # rad/s

behavior_period: 0.8        # [paper] 350 iterations in 280 s (000 sec. IV-A) -> 0.8 s
control_period: 0.1         # [assumed] 000 gives none for ODIN; URIS's 0.1 s (001/002)

sensors:
  camera:
    # [paper] color camera pointed along X + color-segmentation detector, codification
    # [f_x, f_y, f_z] normalized to [-1, 1] (000 Table I, Fig. 10).
    # [assumed] field of view, as for URIS: 60 x 45 deg in water.
    fov_h_deg: 60.0
    fov_v_deg: 45.0
    min_range: 0.1          # [assumed] closer, the target fills the image: segmentation fails
    max_range: 5.0          # [assumed] color segmentation in a clear pool
    # [paper] reward 1 "when the target is around the vehicle's relative position x = 2"
    # (000 sec. IV-A), with |f_x| < 0.15 (000 Table I) -> f_x = 0 at 2 m: range_ref 2.0.
    # [assumed] range_scale 2.5: f_x = -0.8 at the camera, +1 from 4.5 m on (the camera
    # sees to 5 m, so f_x saturates only in the last half metre of what it sees, and shows
    # whether the target nears over the rest); the reward band |f_x| < 0.15 is 1.6-2.4 m
    # and the r = 0 band |f_x| < 0.4 is 1.0-3.0 m.
    range_ref: 2.0
    range_scale: 2.5
    pixel_noise: 0.01       # [assumed] ~1% segmentation centroid jitter
    dropout: 0.0            # [assumed] no missed frames by default
    offset: [0.32, 0.0, 0.0]  # [assumed] camera at the front of the hull
  positioning:
    # [assumed] 000 does not say how ODIN was positioned in the pool; the simulated
    # missions need pose and velocity: URIS-like noise levels.
    position_noise: 0.01
    yaw_noise: 0.01
    velocity_noise: 0.005

# [paper] 8 thrusters, 4 horizontal and 4 vertical (000 sec. IV).
# [assumed] layout and thrust: the horizontal four on a 0.38 m circle (outside the 0.315 m
# hull) at 45, 135, 225 and 315 deg, each pointing tangentially (a vectored "X" layout:
# any mix of X, Y and N); the vertical four at the same places pointing down. 30 N each
# (~3 kgf thrusters for a ~130 kg vehicle). Pure surge or sway gets 4 * 30 * cos 45 =
# 85 N -> top speed 10 u + 78 u^2 = 85 -> 0.98 m/s; heave 120 N.
thrusters:
  - {name: h_fr, position: [0.2687, 0.2687, 0.0], direction: [-0.7071, 0.7071, 0.0], max_thrust: 30.0}
  - {name: h_fl, position: [-0.2687, 0.2687, 0.0], direction: [-0.7071, -0.7071, 0.0], max_thrust: 30.0}
  - {name: h_rl, position: [-0.2687, -0.2687, 0.0], direction: [0.7071, -0.7071, 0.0], max_thrust: 30.0}
  - {name: h_rr, position: [0.2687, -0.2687, 0.0], direction: [0.7071, 0.7071, 0.0], max_thrust: 30.0}
  - {name: v_fr, position: [0.2687, 0.2687, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 30.0}
  - {name: v_fl, position: [-0.2687, 0.2687, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 30.0}
  - {name: v_rl, position: [-0.2687, -0.2687, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 30.0}
  - {name: v_rr, position: [0.2687, -0.2687, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 30.0}

physics:
  # [assumed] mass slightly under the displaced 130.9 kg: slightly positive buoyancy
  # (B - W = 14 N, ~1%).
  mass: 129.5
  weight: 1270.4            # W = m g = 129.5 * 9.81
  buoyancy: 1284.4          # B = rho g V = 1000 * 9.81 * 0.1309
  inertia_z: 5.14           # [assumed] uniform solid sphere, 2/5 m r^2 = 0.4 * 129.5 * 0.315^2
  # [assumed] sphere added mass: half the displaced water mass per translational DOF;
  # none in yaw for an ideal sphere.
  added_mass: {x: 65.5, y: 65.5, z: 65.5, yaw: 0.0}
  # [assumed] linear damping scaled up from small-ROV figures (BlueROV2 ~4 N s/m, Wu 2018)
  # by the larger wetted surface; yaw: thruster pods, order-of-magnitude guess.
  linear_damping: {x: 10.0, y: 10.0, z: 10.0, yaw: 2.0}
  # [assumed] sphere drag 0.5 rho Cd A, Cd = 0.5: 0.5 * 1000 * 0.5 * 0.312 = 78 N s^2/m^2;
  # yaw: eight thruster pods at a 0.38 m arm.
  quadratic_damping: {x: 78.0, y: 78.0, z: 78.0, yaw: 4.0}
  dt: 0.01                  # [assumed] 10 physics steps per control period

control:
  # [assumed] 000 §IV-A: "the low level controller that controls the yaw angle, the depth
  # and the surge and sway velocities". Here every DOF has a velocity loop, heave and yaw
  # rate included (the tracking's Z acts on heave velocity, and the recovery turns at a
  # yaw rate): with no behavior turning it, ODIN's yaw rate is held at 0, which keeps the
  # heading up to the drift of the disturbances, not as an angle loop would.
  # [assumed] PI on each velocity (N per m/s, N m per rad/s) on top of a damping and
  # net-buoyancy feed-forward, tuned on this model (kp * control_period / (m + m_added)
  # ~ 0.5).
  # Documented settling times (step from rest to the velocity limit, within 5%; checked
  # by tests/test_sim.py::SETTLING_S): x 1.5 s, y 1.5 s, z 1.0 s, yaw 0.6 s (measured
  # 1.0 / 1.0 / 0.6 / 0.4 s; surge and sway are thrust-limited), overshoot at most 1.1%
  # (yaw; the test allows 3%).
  # The sampled loops stay stable up to kp 3900 for x, y and z and 103 for yaw with these
  # ki, and the depth gains up to 27 times these (the profile check's bounds,
  # tests/test_sim.py::STABLE_UP_TO).
  velocity:
    x: {kp: 900.0, ki: 30.0}
    y: {kp: 900.0, ki: 30.0}
    z: {kp: 900.0, ki: 30.0}
    yaw: {kp: 25.0, ki: 2.0}
  # [assumed] depth hold: depth error (m) -> heave setpoint (m/s), time constant ~1.25 s.
  depth: {kp: 0.8, ki: 0.05}
