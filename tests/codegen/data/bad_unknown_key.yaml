name: bar
geometry: {kind: cylinder, length: 0.15, radius: 0.005}
mesh: {element: tet10, size: 0.004}
materail: {youngs_modulus: 1.0e5, poisson_ratio: 0.45, density: 1070}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
