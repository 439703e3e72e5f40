# tiny.yaml with a single IMU: H U_1 has rank 3 < r = 6 (MATH.md §7). Generated with
# --allow-unobservable, so its sensor sets are marked `observable = false` and the estimator
# must refuse them at compile time (tests/generated/unobservable_ko.cpp).
name: tiny_one_imu
geometry: {kind: box, size: [0.01, 0.01, 0.08]}
mesh: {element: tet4, size: 0.004}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 2.0, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts:
  - {name: tip, region: {plane: {point: [0, 0, 0.08], normal: [0, 0, 1]}}}
sensors:
  imus:
    - {name: a, at: [0.005, 0.01, 0.08]}
simulation: {dt: 0.001}
reduction: {energy: 1.0, max_order: 6}
