//! Built-in scenes: the shipped scenes of `examples/scenes/`, compiled into the binary so that
//! `ldpm run NAME` works anywhere (`ldpm scenes` lists them).

/// (name, one-line description, TOML text).
pub const SCENES: &[(&str, &str, &str)] = &[
    (
        "three_point_bending_small",
        "notched beam D = 50 mm, d0 = 6 mm, static arc-length to 0.15 mm (the default run, ~1 min)",
        include_str!("../../examples/scenes/three_point_bending_small.toml"),
    ),
    (
        "three_point_bending_quick",
        "notched beam D = 50 mm, coarse (d0 = 10 mm), static, to 0.05 mm (test size)",
        include_str!("../../examples/scenes/three_point_bending_quick.toml"),
    ),
    (
        "three_point_bending_d50",
        "notched beam D = 50 mm (Grégoire et al. 2013), d0 = 4 mm, static to 0.15 mm",
        include_str!("../../examples/scenes/three_point_bending_d50.toml"),
    ),
    (
        "three_point_bending_d100",
        "notched beam D = 100 mm, d0 = 4 mm, static",
        include_str!("../../examples/scenes/three_point_bending_d100.toml"),
    ),
    (
        "three_point_bending_d200",
        "notched beam D = 200 mm, d0 = 4 mm, static",
        include_str!("../../examples/scenes/three_point_bending_d200.toml"),
    ),
    (
        "three_point_bending_explicit",
        "notched beam D = 50 mm, d0 = 6 mm, explicit central difference to 0.15 mm",
        include_str!("../../examples/scenes/three_point_bending_explicit.toml"),
    ),
    (
        "three_point_bending_explicit_quick",
        "notched beam D = 50 mm, coarse, explicit (test size)",
        include_str!("../../examples/scenes/three_point_bending_explicit_quick.toml"),
    ),
    (
        "unconfined_compression_cube",
        "100 mm cube, bonded platens, static (Fascetti et al. 2016 set)",
        include_str!("../../examples/scenes/unconfined_compression_cube.toml"),
    ),
    (
        "unconfined_compression_cylinder",
        "100 × 200 mm cylinder, bonded platens, static",
        include_str!("../../examples/scenes/unconfined_compression_cylinder.toml"),
    ),
    (
        "unconfined_compression_quick",
        "30 mm cube, bonded platens, static to just before the peak (test size)",
        include_str!("../../examples/scenes/unconfined_compression_quick.toml"),
    ),
    (
        "unconfined_compression_explicit",
        "100 mm cube, bonded platens, explicit",
        include_str!("../../examples/scenes/unconfined_compression_explicit.toml"),
    ),
    (
        "unconfined_compression_explicit_quick",
        "30 mm cube, bonded platens, explicit (test size)",
        include_str!("../../examples/scenes/unconfined_compression_explicit_quick.toml"),
    ),
    (
        "unconfined_compression_implicit_quick",
        "30 mm cube, bonded platens, implicit dynamics at 9.5 mm/s past the peak (test size, ~3 min)",
        include_str!("../../examples/scenes/unconfined_compression_implicit_quick.toml"),
    ),
    (
        "biaxial_plate",
        "200 × 200 × 50 mm plate (Kupfer et al. 1969), stress ratio in [experiment] ratio, static",
        include_str!("../../examples/scenes/biaxial_plate.toml"),
    ),
    (
        "biaxial_quick",
        "80 × 80 × 20 mm plate, equal biaxial compression to 0.004 mm, static (test size)",
        include_str!("../../examples/scenes/biaxial_quick.toml"),
    ),
    (
        "tensile_splitting_d76",
        "Brazilian disc D = 76 mm (Bažant et al. 1991), bearing strips 0.1 D, static",
        include_str!("../../examples/scenes/tensile_splitting_d76.toml"),
    ),
    (
        "tensile_splitting_quick",
        "Brazilian disc D = 40 mm, coarse, static (test size)",
        include_str!("../../examples/scenes/tensile_splitting_quick.toml"),
    ),
    (
        "elastic_cube",
        "50 mm cube, elastic law, sliding platens, one increment to ε = 1e-4 (the `ldpm elastic` default)",
        include_str!("../../examples/scenes/elastic_cube.toml"),
    ),
];

/// The built-in scene of that name.
pub fn get(name: &str) -> Option<&'static str> {
    SCENES.iter().find(|(n, ..)| *n == name).map(|(_, _, t)| *t)
}

/// The scene `ldpm run` runs when none is given.
pub const DEFAULT: &str = "three_point_bending_small";
