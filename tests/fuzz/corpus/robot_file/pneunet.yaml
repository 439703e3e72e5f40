name: p
geometry: {kind: pneunet, length: 0.08, chambers: 2, ribs: 3, wall: 0.002}
mesh: {size: 0.004}
material: {youngs_modulus: 6.0e5, poisson_ratio: 0.45, density: 1070}
fixed: [{box: {min: [0, 0, 0], max: [1, 1, 0.001]}, tolerance: 0}]
