// GEAF census per design: one workgroup per design walks the poses of the region's mirror half
// (relative to the design's centre (0, 0, centre_z); each pose counted for the region poses it
// stands for, GeafParams.single_poses) and reduces in a fixed tree order to one Census, with the
// link-interference clearances of every reachable pose. Poses whose singularity verdict the
// device leaves to the host (STATUS_UNDECIDED) are not counted: (design, pose) of each is
// appended to the undecided list (atomic counter; entries past the capacity are dropped, and the
// census's `undecided` count tells the host which designs lost some).

struct GeafParams {
    // Designs in this chunk.
    n_designs: u32,
    // Region poses in this chunk.
    n_poses: u32,
    // Entries of the undecided list.
    undecided_capacity: u32,
    // Poses of the chunk, from its first, that stand for themselves; each of the others stands
    // for two (the region's mirror half: src/region.rs MIRROR_HALF).
    single_poses: u32,
}

// (struct Census: shaders/census.wgsl.)

@group(0) @binding(0) var<uniform> gp: GeafParams;
@group(0) @binding(1) var<storage, read> designs: array<Design>;
@group(0) @binding(2) var<storage, read> region: array<Pose>;
@group(0) @binding(3) var<storage, read_write> census: array<Census>;
@group(0) @binding(4) var<storage, read_write> undecided_count: array<atomic<u32>>;
// (design index in the chunk, pose index in the chunk).
@group(0) @binding(5) var<storage, read_write> undecided: array<vec2<u32>>;

var<workgroup> sh_sum: array<real, GEAF_WG>;
var<workgroup> sh_excess: array<real, GEAF_WG>;
// unreachable, out of stroke, singular, undecided.
var<workgroup> sh_counts: array<vec4<u32>, GEAF_WG>;
var<workgroup> sh_rail: array<real, GEAF_WG>;
// pose, first, second.
var<workgroup> sh_rail_at: array<vec3<u32>, GEAF_WG>;
var<workgroup> sh_link: array<real, GEAF_WG>;
var<workgroup> sh_link_at: array<vec3<u32>, GEAF_WG>;

// Whether clearance (d, at) is smaller than (best, best_at): smaller distance, ties to the
// smaller pose index.
fn closer(d: real, at: vec3<u32>, best: real, best_at: vec3<u32>) -> bool {
    return d < best || (d == best && at.x < best_at.x);
}

@compute @workgroup_size(GEAF_WG)
fn geaf_census(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let di = wid.y * nwg.x + wid.x;
    if (di >= gp.n_designs) {
        return;
    }
    let d = designs[di];
    // A design the census does not measure (no region) gets an empty census.
    let n_poses = select(0u, gp.n_poses, d.region != 0.0);
    var sum: real = 0.0;
    var excess: real = 0.0;
    var counts = vec4<u32>(0u);
    var rail: real = CLEARANCE_NONE;
    var rail_at = vec3<u32>(NO_POSE, 0u, 0u);
    var link: real = CLEARANCE_NONE;
    var link_at = vec3<u32>(NO_POSE, 0u, 0u);
    for (var p = lid; p < n_poses; p += GEAF_WG) {
        let rp = region[p];
        let pos = vec3<real>(rp.p[0], rp.p[1], d.centre_z + rp.p[2]);
        let e = eval_pose(d, pos, rp.r);
        // The region poses this one stands for.
        let times = select(2u, 1u, p < gp.single_poses);
        if (e.status == STATUS_UNREACHABLE) {
            counts.x += times;
            continue;
        }
        // Poses ascend per invocation: a strictly smaller distance replaces.
        let lc = link_clearance(d, e.lambda, e.b);
        if (lc.rail < rail) {
            rail = lc.rail;
            rail_at = vec3<u32>(p, lc.rail_first, lc.rail_second);
        }
        if (lc.link < link) {
            link = lc.link;
            link_at = vec3<u32>(p, lc.link_first, lc.link_second);
        }
        if (e.status == STATUS_UNDECIDED) {
            counts.w += 1u;
            let k = atomicAdd(&undecided_count[0], 1u);
            if (k < gp.undecided_capacity) {
                undecided[k] = vec2<u32>(di, p);
            }
            continue;
        }
        excess = max(excess, e.excess);
        if (!e.in_stroke) {
            counts.y += times;
        }
        if (e.status == STATUS_SINGULAR) {
            counts.z += times;
        } else {
            sum += real(times) * e.eaf;
        }
    }
    sh_sum[lid] = sum;
    sh_excess[lid] = excess;
    sh_counts[lid] = counts;
    sh_rail[lid] = rail;
    sh_rail_at[lid] = rail_at;
    sh_link[lid] = link;
    sh_link_at[lid] = link_at;
    workgroupBarrier();
    for (var s = GEAF_WG / 2u; s > 0u; s >>= 1u) {
        if (lid < s) {
            sh_sum[lid] += sh_sum[lid + s];
            sh_excess[lid] = max(sh_excess[lid], sh_excess[lid + s]);
            sh_counts[lid] += sh_counts[lid + s];
            if (closer(sh_rail[lid + s], sh_rail_at[lid + s], sh_rail[lid], sh_rail_at[lid])) {
                sh_rail[lid] = sh_rail[lid + s];
                sh_rail_at[lid] = sh_rail_at[lid + s];
            }
            if (closer(sh_link[lid + s], sh_link_at[lid + s], sh_link[lid], sh_link_at[lid])) {
                sh_link[lid] = sh_link[lid + s];
                sh_link_at[lid] = sh_link_at[lid + s];
            }
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        var c: Census;
        c.sum = sh_sum[0];
        c.stroke_excess = sh_excess[0];
        c.link_rail = sh_rail[0];
        c.link_link = sh_link[0];
        c.unreachable = sh_counts[0].x;
        c.out_of_stroke = sh_counts[0].y;
        c.singular = sh_counts[0].z;
        c.undecided = sh_counts[0].w;
        c.link_rail_pose = sh_rail_at[0].x;
        c.link_rail_first = sh_rail_at[0].y;
        c.link_rail_second = sh_rail_at[0].z;
        c.link_link_pose = sh_link_at[0].x;
        c.link_link_first = sh_link_at[0].y;
        c.link_link_second = sh_link_at[0].z;
        census[di] = c;
    }
}
