// How the 3D view draws the global map's voxels (pure functions, no three.js, no DOM): coloured
// by height with viridis, a perceptually uniform colormap whose lightness rises with the value,
// and without the floor's voxels unless asked.
//
// The floor: the server sends the global map's occupied voxels (an OctoMap cut at the depth
// whose voxel count fits its budget, foxglove.SceneUpdate entity "map", one cube a voxel), and
// the depth camera sees the floor, the plane z = 0 of the simulator's worlds. The octree's cells
// at every depth have a face on z = 0, so the floor's points fill the layer of cells that touch
// the plane: those whose bottom face is at or below it. That layer also holds the lowest cells of
// whatever stands on the floor (a post's foot): the map cannot tell them apart, and they go with
// the floor.

export const FLOOR_Z = 0;  // m, the worlds' floor plane
// m, float32 slack on a cell's bottom face (the server's centres and sizes are float32).
const FLOOR_TOLERANCE = 1e-3;
// m, the least height the colormap spans: a map hardly taller than the floor (early in a
// flight) does not use the whole colormap, which would make a thin layer read as a tall map.
export const MIN_COLOUR_SPAN = 1;

// Viridis sampled at t = 0, 1/8, ..., 1 (sRGB, 0..255); linear in between.
const VIRIDIS = [
  [68, 1, 84], [71, 45, 123], [59, 82, 139], [44, 114, 142], [33, 144, 140],
  [39, 173, 129], [93, 200, 99], [170, 220, 50], [253, 231, 37],
];

// Viridis at t (clamped to 0..1; NaN reads as 0): {r, g, b} in 0..1.
export function viridis(t) {
  const x = Number.isNaN(t) ? 0 : Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
  const f = x - i;
  const [a, b] = [VIRIDIS[i], VIRIDIS[i + 1]];
  return { r: (a[0] + f * (b[0] - a[0])) / 255, g: (a[1] + f * (b[1] - a[1])) / 255, b: (a[2] + f * (b[2] - a[2])) / 255 };
}

// Whether a map cube ({pose: {position}, size}) is one of the floor's voxels: its bottom face is
// at or below the floor plane.
export function isFloorVoxel(cube, floorZ = FLOOR_Z) {
  return cube.pose.position.z - cube.size.z / 2 <= floorZ + FLOOR_TOLERANCE;
}

// The map's cubes as the 3D view draws them: coloured by the height of their centres over the
// map's z range [lo, hi] (the lowest centre viridis(0), the highest viridis(1), every voxel
// counted, the floor's too, so that the colours stay put when the floor is shown or hidden;
// hi is at least lo + MIN_COLOUR_SPAN), opaque, and without the floor's voxels unless showFloor.
// Returns {cubes, floor: how many are the floor's, zRange: [lo, hi] (null for no voxel)}.
export function styleMapVoxels(cubes, { showFloor = false, floorZ = FLOOR_Z } = {}) {
  if (!cubes || cubes.length === 0) return { cubes: [], floor: 0, zRange: null };
  let lo = Infinity, hi = -Infinity;
  for (const c of cubes) {
    lo = Math.min(lo, c.pose.position.z);
    hi = Math.max(hi, c.pose.position.z);
  }
  hi = Math.max(hi, lo + MIN_COLOUR_SPAN);
  const span = hi - lo;
  const out = [];
  let floor = 0;
  for (const c of cubes) {
    const isFloor = isFloorVoxel(c, floorZ);
    if (isFloor) floor += 1;
    if (isFloor && !showFloor) continue;
    const t = (c.pose.position.z - lo) / span;
    out.push({ ...c, color: { ...viridis(t), a: 1 } });
  }
  return { cubes: out, floor, zRange: [lo, hi] };
}
