//! Bounds on what an input file or message may carry: a mine, section, campaign or scenario file
//! is a regular file under a stated size, and its polygons and site lists stay under stated
//! counts. A surveyed section from a tunnel scanner at a centimetre along a 15 m outline has about
//! 1500 points, and a campaign a shift can drill has tens of sites: the limits leave that room
//! many times over while refusing a file that would take minutes or gigabytes to plan.

/// Most points one cross-section polygon may have.
pub const MAX_SECTION_POINTS: usize = 4096;

/// Most sections a mine file may name.
pub const MAX_MINE_SECTIONS: usize = 1024;

/// Most drill sites a mine file (or a campaign's site list) may name.
pub const MAX_SITES: usize = 1024;

/// Largest TOML file read (scenario, mine, campaign, robot spec, controller or agent config).
pub const MAX_CONFIG_FILE_BYTES: u64 = 1 << 20;

/// Largest cross-section JSON file read (it may hold many surveyed sections).
pub const MAX_SECTIONS_FILE_BYTES: u64 = 8 << 20;

/// Most robots of one role (Stingers, deployment or support robots) a campaign may name.
pub const MAX_ROBOTS_PER_ROLE: usize = 64;
