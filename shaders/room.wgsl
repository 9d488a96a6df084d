// The column volume on the device (src/room/columns.rs, src/gpu/kernels/room.rs): one
// invocation per vertical line (x, y) of one design at R = I. It writes the line's
// reachable, in-stroke length and its length free of link interference; the host sums the
// columns in f64.
//
// Per chain, the heights w above the rail start at which the chain is reachable and in stroke
// are a few intervals with closed-form ends (disc >= 0; c >= 0 and |d| >= l; c <= L or
// |d - L a| <= l); their intersection over the six chains is the workspace on the line. The
// link rule is decided on the z cells of the box's lattice inside each interval: the pairs
// whose boxes or capsule bound keep them clear are skipped, the others walked, measured
// exactly only where the links have moved by the last distance's slack. Struct layouts mirror
// src/gpu/layout.rs (checked by tests/gpu_shaders.rs).

struct RoomParams {
    // Index of the chunk's first column (over its designs, design-major).
    first: u32,
    // Columns in this chunk.
    count: u32,
    // Columns per side (N) and rows computed per design (N, or half of it with the mirror).
    n: u32,
    rows: u32,
}

struct RoomDesign {
    a0: array<real, 18>,
    a: array<real, 18>,
    bp: array<real, 18>,
    l: array<real, CHAINS>,
    // The box's lower corner and the cell sizes (mm).
    lo: array<real, 3>,
    h: array<real, 3>,
    lambda_max: real,
    clearance: real,
}

@group(0) @binding(0) var<uniform> rp: RoomParams;
@group(0) @binding(1) var<storage, read> rooms: array<RoomDesign>;
@group(0) @binding(2) var<storage, read_write> lengths: array<real>;

// At most this many intervals on a line, and decision points in one interval.
const ROOM_CAP: u32 = 8u;
const ROOM_POINTS: u32 = 160u;

struct Ivs {
    n: u32,
    at: array<vec2<real>, 8>,
}

fn ivs_push(s: ptr<function, Ivs>, lo: real, hi: real) {
    if (!(hi > lo)) {
        return;
    }
    let n = (*s).n;
    if (n > 0u && (*s).at[n - 1u].y >= lo) {
        (*s).at[n - 1u].y = max((*s).at[n - 1u].y, hi);
    } else if (n < ROOM_CAP) {
        (*s).at[n] = vec2<real>(lo, hi);
        (*s).n = n + 1u;
    }
}

fn ivs_intersect(a: Ivs, b: Ivs) -> Ivs {
    var out: Ivs;
    out.n = 0u;
    var i = 0u;
    var j = 0u;
    loop {
        if (i >= a.n || j >= b.n) {
            break;
        }
        ivs_push(&out, max(a.at[i].x, b.at[j].x), min(a.at[i].y, b.at[j].y));
        if (a.at[i].y < b.at[j].y) {
            i = i + 1u;
        } else {
            j = j + 1u;
        }
    }
    return out;
}

fn rv(x: array<real, 18>, i: u32) -> vec3<real> {
    return vec3<real>(x[3u * i], x[3u * i + 1u], x[3u * i + 2u]);
}

// The heights z (within [z_lo, z_hi]) of the line through (x, y) at which chain i is reachable
// and in stroke (src/room/columns.rs Chain::heights).
fn chain_heights(d: u32, i: u32, x: real, y: real, z_lo: real, z_hi: real) -> Ivs {
    var out: Ivs;
    out.n = 0u;
    let a0 = rv(rooms[d].a0, i);
    let av = rv(rooms[d].a, i);
    let bp = rv(rooms[d].bp, i);
    let dx = x + bp.x - a0.x;
    let dy = y + bp.y - a0.y;
    let shift = bp.z - a0.z;
    let l2 = rooms[d].l[i] * rooms[d].l[i];
    let big_l = rooms[d].lambda_max;
    let p = av.x * dx + av.y * dy;
    let q = dx * dx + dy * dy;
    var lo = z_lo + shift;
    var hi = z_hi + shift;
    let qa = av.z * av.z - 1.0;
    let qb = p * av.z;
    let qc = p * p - q + l2;
    if (qa < -1e-6) {
        let disc = qb * qb - qa * qc;
        if (!(disc >= 0.0)) {
            return out;
        }
        let s = sqrt(disc);
        lo = max(lo, (-qb + s) / qa);
        hi = min(hi, (-qb - s) / qa);
    } else if (abs(qb) > 0.0) {
        let w0 = -qc / (2.0 * qb);
        if (qb > 0.0) {
            lo = max(lo, w0);
        } else {
            hi = min(hi, w0);
        }
    } else if (qc < 0.0) {
        return out;
    }
    if (av.z > 0.0) {
        lo = max(lo, -p / av.z);
    } else if (p < 0.0) {
        return out;
    }
    if (!(hi > lo)) {
        return out;
    }
    var cuts: array<real, 5>;
    var n = 0u;
    var cand: array<real, 5>;
    var nc = 0u;
    if (l2 > q) {
        let s = sqrt(l2 - q);
        cand[nc] = -s;
        cand[nc + 1u] = s;
        nc = nc + 2u;
    }
    if (av.z > 0.0) {
        cand[nc] = (big_l - p) / av.z;
        nc = nc + 1u;
    }
    let ex = dx - big_l * av.x;
    let ey = dy - big_l * av.y;
    let q1 = ex * ex + ey * ey;
    if (l2 > q1) {
        let s = sqrt(l2 - q1);
        cand[nc] = big_l * av.z - s;
        cand[nc + 1u] = big_l * av.z + s;
        nc = nc + 2u;
    }
    for (var k = 0u; k < nc; k = k + 1u) {
        let w = cand[k];
        if (w > lo && w < hi) {
            // Insertion in order.
            var at = n;
            loop {
                if (at == 0u || cuts[at - 1u] <= w) {
                    break;
                }
                cuts[at] = cuts[at - 1u];
                at = at - 1u;
            }
            cuts[at] = w;
            n = n + 1u;
        }
    }
    var start = lo;
    for (var k = 0u; k <= n; k = k + 1u) {
        var stop = hi;
        if (k < n) {
            stop = cuts[k];
        }
        if (stop > start) {
            let w = 0.5 * (start + stop);
            let c = p + av.z * w;
            let f0 = q + w * w - l2;
            let ew = w - big_l * av.z;
            let f1 = q1 + ew * ew - l2;
            if (f0 >= 0.0 && (c <= big_l || f1 <= 0.0)) {
                ivs_push(&out, start - shift, stop - shift);
            }
        }
        start = stop;
    }
    return out;
}

// Chain i's slider travel at height z of the line (x, y).
fn room_travel(d: u32, i: u32, x: real, y: real, z: real) -> real {
    let a0 = rv(rooms[d].a0, i);
    let av = rv(rooms[d].a, i);
    let bp = rv(rooms[d].bp, i);
    let dv = vec3<real>(x + bp.x - a0.x, y + bp.y - a0.y, z + bp.z - a0.z);
    let c = dot(av, dv);
    return c - sqrt(c * c - dot(dv, dv) + rooms[d].l[i] * rooms[d].l[i]);
}

// Slider and platform joint of chain i at height z.
fn link_ends(d: u32, i: u32, x: real, y: real, z: real, lambda: real) -> array<vec3<real>, 2> {
    let a0 = rv(rooms[d].a0, i);
    let av = rv(rooms[d].a, i);
    let bp = rv(rooms[d].bp, i);
    return array<vec3<real>, 2>(a0 + lambda * av, vec3<real>(x + bp.x, y + bp.y, z + bp.z));
}

fn boxes_apart(alo: vec3<real>, ahi: vec3<real>, blo: vec3<real>, bhi: vec3<real>, below: real) -> bool {
    let g = max(max(alo - bhi, blo - ahi), vec3<real>(0.0));
    // The relative slack of src/collision.rs boxes_apart, widened for f32.
    let r = below * (1.0 + 1e-5);
    return dot(g, g) > r * r;
}

// The decision point k of an interval starting in cell k0: its height and length.
fn decision(z0: real, z1: real, k: u32, k0: i32, lo_z: real, hz: real) -> vec2<real> {
    let c_lo = lo_z + real(k0 + i32(k)) * hz;
    let a = max(c_lo, z0);
    let b = min(c_lo + hz, z1);
    let centre = c_lo + 0.5 * hz;
    var at = 0.5 * (a + b);
    if (a <= centre && centre <= b) {
        at = centre;
    }
    return vec2<real>(at, max(b - a, 0.0));
}

// The interval's length free of link interference.
fn free_length(d: u32, x: real, y: real, z0: real, z1: real) -> real {
    let lo_z = rooms[d].lo[2];
    let hz = rooms[d].h[2];
    let clearance = rooms[d].clearance;
    let k0 = i32(floor((z0 - lo_z) / hz));
    let k1 = i32(floor((z1 - lo_z) / hz));
    let m = min(u32(max(k1 - k0 + 1, 0)), ROOM_POINTS);
    if (m == 0u) {
        return 0.0;
    }
    let mid = m / 2u;
    let zmid = decision(z0, z1, mid, k0, lo_z, hz).x;
    // Per chain: the travel's range and its value at the middle point.
    var tmin: array<real, CHAINS>;
    var tmax: array<real, CHAINS>;
    var tmid: array<real, CHAINS>;
    var zfirst = decision(z0, z1, 0u, k0, lo_z, hz).x;
    var zlast = decision(z0, z1, m - 1u, k0, lo_z, hz).x;
    for (var i = 0u; i < CHAINS; i = i + 1u) {
        tmin[i] = 1e30;
        tmax[i] = -1e30;
        for (var k = 0u; k < m; k = k + 1u) {
            let t = room_travel(d, i, x, y, decision(z0, z1, k, k0, lo_z, hz).x);
            tmin[i] = min(tmin[i], t);
            tmax[i] = max(tmax[i], t);
        }
        tmid[i] = room_travel(d, i, x, y, zmid);
    }
    var bad: array<u32, 5>;
    for (var i = 0u; i < CHAINS; i = i + 1u) {
        // Link i's box over the points, its capsule radius about the middle point.
        let ea = link_ends(d, i, x, y, zfirst, tmin[i]);
        let eb = link_ends(d, i, x, y, zlast, tmax[i]);
        let ilo = min(min(ea[0], ea[1]), min(eb[0], eb[1]));
        let ihi = max(max(ea[0], ea[1]), max(eb[0], eb[1]));
        let ri = max(max(tmax[i] - tmid[i], tmid[i] - tmin[i]), max(zlast - zmid, zmid - zfirst));
        let em = link_ends(d, i, x, y, zmid, tmid[i]);
        for (var j = 0u; j < CHAINS; j = j + 1u) {
            if (j == i) {
                continue;
            }
            for (var side = 0u; side < 2u; side = side + 1u) {
                let rail = side == 0u;
                if (!rail && j < i) {
                    continue;
                }
                var olo: vec3<real>;
                var ohi: vec3<real>;
                var slack = ri;
                var dmid: real;
                let r0 = rv(rooms[d].a0, j);
                let r1 = r0 + rooms[d].lambda_max * rv(rooms[d].a, j);
                if (rail) {
                    olo = min(r0, r1);
                    ohi = max(r0, r1);
                    dmid = segment_distance(em[0], em[1], r0, r1);
                } else {
                    let fa = link_ends(d, j, x, y, zfirst, tmin[j]);
                    let fb = link_ends(d, j, x, y, zlast, tmax[j]);
                    olo = min(min(fa[0], fa[1]), min(fb[0], fb[1]));
                    ohi = max(max(fa[0], fa[1]), max(fb[0], fb[1]));
                    slack = slack + max(max(tmax[j] - tmid[j], tmid[j] - tmin[j]), max(zlast - zmid, zmid - zfirst));
                    let fm = link_ends(d, j, x, y, zmid, tmid[j]);
                    dmid = segment_distance(em[0], em[1], fm[0], fm[1]);
                }
                if (boxes_apart(ilo, ihi, olo, ohi, clearance) || dmid - slack >= clearance) {
                    continue;
                }
                // The walk.
                var spare: real = -1.0;
                var last_ti: real = 0.0;
                var last_tj: real = 0.0;
                var last_z: real = 0.0;
                for (var k = 0u; k < m; k = k + 1u) {
                    let zk = decision(z0, z1, k, k0, lo_z, hz).x;
                    let ti = room_travel(d, i, x, y, zk);
                    let tj = room_travel(d, j, x, y, zk);
                    let dz = abs(zk - last_z);
                    var moved = max(abs(ti - last_ti), dz);
                    if (!rail) {
                        moved = moved + max(abs(tj - last_tj), dz);
                    }
                    if (spare > 0.0 && moved < spare) {
                        continue;
                    }
                    let li = link_ends(d, i, x, y, zk, ti);
                    var dist: real;
                    if (rail) {
                        dist = segment_distance(li[0], li[1], r0, r1);
                    } else {
                        let lj = link_ends(d, j, x, y, zk, tj);
                        dist = segment_distance(li[0], li[1], lj[0], lj[1]);
                    }
                    if (dist < clearance) {
                        bad[k / 32u] = bad[k / 32u] | (1u << (k % 32u));
                    }
                    spare = dist - clearance;
                    last_ti = ti;
                    last_tj = tj;
                    last_z = zk;
                }
            }
        }
    }
    var free_len: real = 0.0;
    for (var k = 0u; k < m; k = k + 1u) {
        if ((bad[k / 32u] & (1u << (k % 32u))) == 0u) {
            free_len = free_len + decision(z0, z1, k, k0, lo_z, hz).y;
        }
    }
    return free_len;
}

@compute @workgroup_size(ROOM_WG)
fn room_columns(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = (wid.y * nwg.x + wid.x) * ROOM_WG + lid;
    if (t >= rp.count) {
        return;
    }
    let g = rp.first + t;
    let per = rp.n * rp.rows;
    let d = g / per;
    let c = g % per;
    let iy = c / rp.n;
    let ix = c % rp.n;
    let x = rooms[d].lo[0] + (real(ix) + 0.5) * rooms[d].h[0];
    let y = rooms[d].lo[1] + (real(iy) + 0.5) * rooms[d].h[1];
    let z_lo = rooms[d].lo[2];
    let z_hi = z_lo + real(rp.n) * rooms[d].h[2];
    var line_set = chain_heights(d, 0u, x, y, z_lo, z_hi);
    for (var i = 1u; i < CHAINS; i = i + 1u) {
        if (line_set.n == 0u) {
            break;
        }
        line_set = ivs_intersect(line_set, chain_heights(d, i, x, y, z_lo, z_hi));
    }
    var v: real = 0.0;
    var free_len: real = 0.0;
    for (var k = 0u; k < line_set.n; k = k + 1u) {
        v = v + (line_set.at[k].y - line_set.at[k].x);
        free_len = free_len + free_length(d, x, y, line_set.at[k].x, line_set.at[k].y);
    }
    lengths[2u * t] = v;
    lengths[2u * t + 1u] = free_len;
}
