// The local east-north frame of a geodetic session, in closed form: WGS84 to ECEF to
// east-north-up at the origin (what GeographicLib's LocalCartesian computes), for the contract
// tests' own values.
export const origin = [2.35, 48.85];
const a = 6378137.0;
const f = 1 / 298.257223563;
const e2 = f * (2 - f);
const rad = Math.PI / 180;

function ecef([lon, lat]) {
  const n = a / Math.sqrt(1 - e2 * Math.sin(lat * rad) ** 2);
  return [n * Math.cos(lat * rad) * Math.cos(lon * rad), n * Math.cos(lat * rad) * Math.sin(lon * rad), n * (1 - e2) * Math.sin(lat * rad)];
}
const o = ecef(origin);
// East, north of a [lon, lat] point, m.
export function enu(p) {
  const [x, y, z] = ecef(p).map((v, i) => v - o[i]);
  const [lam, phi] = [origin[0] * rad, origin[1] * rad];
  return [-Math.sin(lam) * x + Math.cos(lam) * y,
    -Math.sin(phi) * Math.cos(lam) * x - Math.sin(phi) * Math.sin(lam) * y + Math.cos(phi) * z];
}
// [lon, lat] of a point east, north of the origin, to first order (about 1 mm off at 100 m):
// what a ground station's simulator sends as a fix.
export function lonLat([east, north]) {
  const phi = origin[1] * rad;
  const w = Math.sqrt(1 - e2 * Math.sin(phi) ** 2);
  return [origin[0] + east / ((a / w) * Math.cos(phi)) / rad, origin[1] + north / ((a * (1 - e2)) / w ** 3) / rad];
}
