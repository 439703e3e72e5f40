# The thesis's silicone bar (chapter 4.1): a cylinder 0.15 m long, 0.01 m in diameter, clamped at
# z = 0, loaded by contact forces on 10 surface segments along its length. Keys: docs/robot-file.md.
name: bar
geometry: {kind: cylinder, length: 0.15, radius: 0.005}
mesh: {element: tet10, size: 0.004}
material:
  youngs_modulus: 1.0e5        # Pa, soft silicone (EcoFlex-like)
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
# observe at most r = 9 (MATH.md §7, docs/math.md); every case keeps >= 97.9 % of the Hankel energy.
reduction: {energy: 0.999, max_order: 9, output: positions}
