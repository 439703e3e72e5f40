# The thesis's silicone bar (chapter 4.1): a cylinder 0.15 m long, 0.01 m in diameter, clamped at
# z = 0, loaded by contact forces on 10 surface segments along its length. Keys: docs/robot-file.md.
name: bar
geometry: {kind: cylinder, length: 0.15, radius: 0.005}
mesh: {element: tet10, size: 0.004}
material:
  # Pa: a Dragon Skin 30-class silicone, as the PneuNet. First natural frequency 1.5 Hz, so the
  # demo's quasi-static loads (0.15 Hz band, docs/demo.md) are well below it.
  youngs_modulus: 6.0e5
  poisson_ratio: 0.45
  density: 1070                # kg/m^3
  rayleigh: {mass: 0.5, stiffness: 0.002}
fixed:
  - {plane: {point: [0, 0, 0], normal: [0, 0, 1]}}
contacts:
  - {segments: {axis: z, from: 0.0, to: 0.15, count: 10, prefix: seg}}
sensors:
  imus:
    - {name: imu0, at: [0, 0.005, 0.05]}
    - {name: imu1, at: [0, 0.005, 0.10]}
    - {name: imu2, at: [0, 0.005, 0.14]}    # near the tip, on the lateral surface
simulation: {dt: 0.001}
# max_order 9: one IMU measures a rigid rotation of its plate, 3 independent values, so 3 IMUs
# observe at most r = 9 (MATH.md §7, docs/math.md). The energy alone gives r = 6-8 for seg2..seg9;
# seg0 and seg1, near the clamp, are capped at 9 (99.4 %, 99.7 % of the Hankel energy).
reduction: {energy: 0.999, max_order: 9, output: positions}
