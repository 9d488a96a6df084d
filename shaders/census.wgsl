// The census record of one design, written by geaf_census and read by full_reduce.

// Workspace census of one design over the poses of a chunk (src/accuracy.rs GeafResult) and
// its smallest link clearances (src/collision.rs RegionLinkClearance; pose indices in the chunk,
// NO_POSE where nothing was measured).
struct Census {
    // Sum of EAF over poses that are neither unreachable, singular nor undecided.
    sum: real,
    stroke_excess: real,
    link_rail: real,
    link_link: real,
    unreachable: u32,
    out_of_stroke: u32,
    singular: u32,
    undecided: u32,
    link_rail_pose: u32,
    link_rail_first: u32,
    link_rail_second: u32,
    link_link_pose: u32,
    link_link_first: u32,
    link_link_second: u32,
}

