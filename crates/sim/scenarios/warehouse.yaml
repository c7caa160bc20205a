# A warehouse: racks from an ASCII aisle map (0.1 m cells, 0.9 m aisles, a 0.6 m cross aisle), two robots following waypoint paths
# down the aisles with pure pursuit.
name: warehouse
step_s: 0.05
bounds: {min: [0.0, 0.0], max: [8.0, 5.0]}
map: {path: warehouse_aisles.txt, resolution: 0.1, origin: [0.0, 0.0]}

objects:
  - {name: crate_a, type: crate, colour: orange, shape: box, center: [0.6, 4.4], size: [0.2, 0.2], mass: 2.0, graspable: false}
  - {name: parcel, type: parcel, colour: brown, shape: box, center: [7.6, 1.5], size: [0.06, 0.06], mass: 0.2, graspable: true}

bins:
  - {name: dock, colour: green, shape: box, center: [0.5, 0.5], size: [0.6, 0.6]}

robots:
  - name: picker1
    pose: [0.5, 0.5, 0.0]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360}
    path: [[1.85, 0.45], [1.85, 4.5], [3.15, 4.5], [3.15, 2.5], [7.25, 2.5], [7.25, 0.45]]
    follow: {speed: 0.22, lookahead: 0.3}
  - name: picker2
    colour: blue
    pose: [7.3, 4.5, 3.14159]
    drive: {preset: turtlebot3_burger}
    lidar: {beams: 360}
    path: [[5.75, 4.5], [5.75, 0.45], [4.45, 0.45], [4.45, 4.5]]
    follow: {speed: 0.22, lookahead: 0.3}
