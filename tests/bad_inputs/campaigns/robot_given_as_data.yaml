name: t
convention: dh
units: {length: mm, angle: deg}
joints:
  - {type: revolute, d: 615, theta: 0, a: 0, alpha: -90, limits: [-180, 180]}
  - {type: revolute, d: 0, theta: -90, a: 705, alpha: 0, limits: [-100, 110]}
  - {type: revolute, d: 0, theta: 0, a: 135, alpha: -90, limits: [-60, 60]}
  - {type: revolute, d: 755, theta: 0, a: 0, alpha: 90, limits: [-180, 180]}
  - {type: revolute, d: 0, theta: 180, a: 0, alpha: 90, limits: [-120, 120]}
  - {type: revolute, d: 85, theta: 0, a: 0, alpha: 90, limits: [-180, 180]}
