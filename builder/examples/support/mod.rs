//! What the SAH fit examples (`fit_sah_links`, `sah_fit_picture`) both start from: the
//! SAH hand file resolved for forward kinematics, and the LAAS Move3D link meshes its bodies
//! were fitted to. Not an example itself (Cargo builds only `examples/*.rs` and
//! `examples/*/main.rs`); each of them declares `mod support;`.

use std::path::PathBuf;

use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_schema::HandModel;

/// The first command-line argument, or `default` when there is none.
pub fn first_arg_or(default: &str) -> String {
    std::env::args().nth(1).unwrap_or_else(|| default.into())
}

/// The directory of the LAAS SAH link meshes (`SAHandRight_*.off`, posed at q = 0) and the
/// hand file `hand_path` resolved; an error names what is missing.
pub fn sah_and_laas_links(
    hand_path: &str,
) -> Result<(PathBuf, HandKinematics), Box<dyn std::error::Error>> {
    let dir = graspdb_fixtures::shared_data::sah_laas_links()
        .ok_or("the LAAS SAH link meshes are not in ../shared/data (set GRASPDB_SHARED_DATA)")?;
    let model = HandModel::from_toml_str(&std::fs::read_to_string(hand_path)?, hand_path)?;
    Ok((dir, HandKinematics::resolve(&model)?))
}
