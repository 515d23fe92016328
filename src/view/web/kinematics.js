// Forward kinematics from the hello message's DH table (standard DH, as docs/KINEMATICS.md):
// joint i is Rz(q_i)·Tz(d_i)·Tx(a_i)·Rx(alpha_i). Plain 4×4 row-major arrays, no three.js, so the
// browser test can compare the page's own TCP with the robot's.

export function multiply(a, b) {
  const r = new Array(16).fill(0);
  for (let i = 0; i < 4; ++i)
    for (let j = 0; j < 4; ++j)
      for (let k = 0; k < 4; ++k) r[i * 4 + j] += a[i * 4 + k] * b[k * 4 + j];
  return r;
}

export function identity() {
  return [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
}

function dhMatrix(q, d, a, alpha) {
  const ct = Math.cos(q), st = Math.sin(q), ca = Math.cos(alpha), sa = Math.sin(alpha);
  return [ct, -st * ca, st * sa, a * ct,
          st, ct * ca, -ct * sa, a * st,
          0, sa, ca, d,
          0, 0, 0, 1];
}

// A UR pose vector [x, y, z, rx, ry, rz] (rotation vector) as a 4×4 matrix.
export function poseMatrix(p) {
  const [x, y, z, rx, ry, rz] = p;
  const angle = Math.hypot(rx, ry, rz);
  let m = identity();
  if (angle > 1e-12) {
    const kx = rx / angle, ky = ry / angle, kz = rz / angle;
    const c = Math.cos(angle), s = Math.sin(angle), v = 1 - c;
    m = [kx * kx * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s, 0,
         kx * ky * v + kz * s, ky * ky * v + c, ky * kz * v - kx * s, 0,
         kx * kz * v - ky * s, ky * kz * v + kx * s, kz * kz * v + c, 0,
         0, 0, 0, 1];
  }
  m[3] = x; m[7] = y; m[11] = z;
  return m;
}

// The base frame, the six joint frames and the TCP; and the points a link passes through
// (each joint's origin, then the d offset along its z, then the a offset along the new x).
export function chain(dh, tcpOffset, q) {
  const frames = [identity()];
  const points = [[0, 0, 0]];
  let t = identity();
  for (let i = 0; i < 6; ++i) {
    const afterD = multiply(t, dhMatrix(q[i], dh.d_m[i], 0, 0));
    points.push([afterD[3], afterD[7], afterD[11]]);
    t = multiply(t, dhMatrix(q[i], dh.d_m[i], dh.a_m[i], dh.alpha_rad[i]));
    points.push([t[3], t[7], t[11]]);
    frames.push(t);
  }
  const tcp = multiply(t, poseMatrix(tcpOffset));
  points.push([tcp[3], tcp[7], tcp[11]]);
  return { frames, points, tcp };
}
