# yaml-language-server: $schema=../../../schemas/profile.schema.json
#
# URIS (missionkit/profiles/uris.yaml) with a camera ten times as noisy as its own: for
# tests/warnings/pixel_noise.yaml.
name: noisy_uris
description: >-
  URIS (University of Girona): 0.35 m spherical hull, 4 thrusters (2 horizontal, 2
  vertical), non-holonomic; surge, heave and yaw controlled, stable in pitch and roll.
geometry:
  shape: sphere
  diameter: 0.35            # [paper] "hull diameter 0.35m" (001 sec. 4.1, 002 sec. 4)

# [paper] "only x, z and yaw degrees of freedom (DOF) can be controlled" (001, 002);
# action-vector order. Sway is never actuated: no thruster points sideways.
dofs: [x, z, yaw]

# [assumed] The velocity a normalized action of 1 asks for. A slow tank vehicle (000 says
# "the vehicle motion is relatively slow" of ODIN's recovery); about a third of the 0.83 m/s top surge speed
# the thrust and drag below give, so the controllers keep authority to spare.
max_velocity:
  x: 0.3                    # m/s
  z: 0.2                    # m/s
  yaw: 0.5                  # rad/s

behavior_period: 0.3        # [paper] "sample time of the SONQL-based behaviors ... 0.3 [s]" (001, 002)
control_period: 0.1         # [paper] "the one of the low level controllers was 0.1 [s]" (001, 002)

sensors:
  camera:
    # [paper] forward-looking color camera + color-segmentation target detector (000
    # Table II, 001/002 Table 1); codification [f_x, f_y] normalized to [-1, 1].
    # [assumed] field of view: a small analog camera of ~80 deg in air behind a flat
    # port loses about a quarter of it to refraction -> 60 x 45 deg in water.
    fov_h_deg: 60.0
    fov_v_deg: 45.0
    min_range: 0.05         # [assumed] closer, the target fills the image and segmentation fails
    max_range: 3.0          # [assumed] color segmentation in clear tank water; the tank is 4.5 m across
    # [assumed] range coding f_x = (range - range_ref) / range_scale, clipped to [-1, 1]:
    # f_x = -0.36 at the closest detectable range, 0 at 0.5 m, +1 from 1.75 m on. The X
    # reward band of 001/002 Table 1 (r = 1 for 0.1 < f_x < 0.4) is then a range of
    # 0.63-1.0 m from the camera: a following distance of ~0.8 m (~1 m center to
    # target), short enough that the vehicle can hold it on either side of a target
    # moving around a 4.5 m tank. (000 Table II prints the band as -0.4 < f_x < 0.1 with
    # overlapping intervals: taken as a transcription slip. The missions use 001's Table 1,
    # whose 0 < f_x < 0.1 earns 0; 002's Table 1 lists only the 0.4-0.5 band at 0, so 0-0.1
    # would earn -1 there.)
    range_ref: 0.5
    range_scale: 1.25
    pixel_noise: 0.2               # a noisy camera: f_x, f_y, f_z jitter by 10% of the image
    dropout: 0.0            # [assumed] no missed frames by default (a profile of one's own may set some)
    offset: [0.18, 0.0, 0.0]  # [assumed] camera at the front of the hull
  positioning:
    # [paper] vision-based positioning from the coded pattern on the tank floor, giving
    # position and velocity (001 sec. 4.1, Fig. 8). [assumed] noise levels: ~1 cm,
    # ~0.6 deg, ~5 mm/s, typical of such a down-looking vision system.
    position_noise: 0.01
    yaw_noise: 0.01
    velocity_noise: 0.005

# [paper] 4 thrusters, 2 horizontal and 2 vertical (000 sec. IV).
# [assumed] layout and thrust: horizontal pair 0.22 m either side of the center (outside
# the 0.175 m hull), pointing forward, differential thrust gives yaw; the vertical pair
# pointing down. 10 N each, a small ~1 kgf ROV thruster. Top speeds follow from the
# damping below: surge 4 u + 24 u^2 = 20 N -> 0.83 m/s.
thrusters:
  - {name: port, position: [0.0, -0.22, 0.0], direction: [1.0, 0.0, 0.0], max_thrust: 10.0}
  - {name: starboard, position: [0.0, 0.22, 0.0], direction: [1.0, 0.0, 0.0], max_thrust: 10.0}
  - {name: vertical_port, position: [0.0, -0.22, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 10.0}
  - {name: vertical_starboard, position: [0.0, 0.22, 0.0], direction: [0.0, 0.0, 1.0], max_thrust: 10.0}

physics:
  # [assumed] mass: slightly less than the displaced 22.45 kg so the vehicle is slightly
  # positively buoyant (B - W = 2.4 N, ~1%), the usual trim of a tank vehicle that must
  # surface on failure.
  mass: 22.2
  weight: 217.8             # W = m g = 22.2 * 9.81
  buoyancy: 220.2           # B = rho g V = 1000 * 9.81 * 0.02245
  # [assumed] yaw inertia of a uniform solid sphere, 2/5 m r^2 = 0.4 * 22.2 * 0.175^2.
  inertia_z: 0.27
  # [assumed] added mass of a sphere: half the displaced water mass per translational DOF
  # (potential flow, e.g. Fossen, Handbook of Marine Craft Hydrodynamics and Motion
  # Control, 2011); an ideal sphere spinning about its center displaces no water -> 0.
  added_mass: {x: 11.2, y: 11.2, z: 11.2, yaw: 0.0}
  # [assumed] linear damping of the order identified for small ROVs (BlueROV2 surge
  # X_u ~ 4 N s/m, C.-J. Wu, "6-DoF modelling and control of a remotely operated vehicle",
  # Flinders Univ., 2018); the same in every direction for a sphere. Yaw: thruster pods
  # and cables, an order-of-magnitude guess.
  linear_damping: {x: 4.0, y: 4.0, z: 4.0, yaw: 0.3}
  # [assumed] quadratic damping from sphere drag 0.5 rho Cd A with Cd = 0.5 (subcritical
  # sphere, Re ~ 1e5): 0.5 * 1000 * 0.5 * 0.0962 = 24 N s^2/m^2, close to BlueROV2's
  # 18-37 (Wu 2018). Yaw: drag of the thruster pods at their 0.22 m arm, rounded up.
  quadratic_damping: {x: 24.0, y: 24.0, z: 24.0, yaw: 0.5}
  dt: 0.01                  # [assumed] physics step: 10 per control period; dt*d/m < 0.05

control:
  # [assumed] PI on each velocity, in physical units (N per m/s, N m per rad/s), on top
  # of a damping (and, for heave, net-buoyancy) feed-forward, so the small integral only
  # has to reject disturbances (current, noise) and adds little overshoot. Tuned on this
  # model: kp * control_period / (m + m_added) ~ 0.5 keeps the sampled loop well damped.
  # Documented settling times (step from rest to the velocity limit, within 5%; checked
  # by tests/test_sim.py::SETTLING_S): x 1.0 s, z 1.0 s, yaw 0.5 s (measured 0.7 / 0.6 /
  # 0.3 s), overshoot at most 1.2% (yaw; the test allows 3%). The sampled loops stay stable up to kp 668 for x and z
  # and 5.4 for yaw with these ki, and the depth gains up to 27 times these (the profile
  # check's bounds, tests/test_sim.py::STABLE_UP_TO; a copy for another vehicle is
  # checked against its own).
  velocity:
    x: {kp: 150.0, ki: 10.0}
    z: {kp: 150.0, ki: 10.0}
    yaw: {kp: 1.5, ki: 0.2}
  # [assumed] depth hold (used when the mission sets world.hold_depth: the papers'
  # "intermediate depth"): depth error (m) -> heave setpoint (m/s), time constant ~1.25 s.
  depth: {kp: 0.8, ki: 0.05}
