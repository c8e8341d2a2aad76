//! Broken hand files each give one clear error naming the field, never a panic.

use graspdb_schema::{HandModel, HandModelError};
use proptest::prelude::*;

fn sah_text() -> String {
    std::fs::read_to_string(format!(
        "{}/../data/hands/sah.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// Parses `text` and returns the error message (which must exist).
fn error_of(text: &str) -> String {
    match HandModel::from_toml_str(text, "test.toml") {
        Ok(_) => panic!("accepted a broken hand file"),
        Err(e) => e.to_string(),
    }
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "fixture lacks {from:?}");
    text.replacen(from, to, 1)
}

/// The SAH file with `from` replaced by `to` (once) is refused, and the error names every
/// one of `parts`.
fn refused(from: &str, to: &str, parts: &[&str]) {
    let e = error_of(&replace_once(&sah_text(), from, to));
    for part in parts {
        assert!(e.contains(part), "{part:?} in {e}");
    }
}

#[test]
fn shipped_hands_are_valid() {
    for f in [
        "sah.toml",
        "barrett_bh8.toml",
        "barrett_bh8_urdf.toml",
        "allegro.toml",
        "shadow.toml",
        "franka_hand.toml",
    ] {
        let path = format!("{}/../data/hands/{f}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        HandModel::from_toml_str(&text, f).unwrap();
    }
}

#[test]
fn empty_file() {
    let e = error_of("  \n# nothing\n");
    assert!(e.contains("test.toml") && e.contains("empty"), "{e}");
    assert!(matches!(
        HandModel::from_toml_str("", "x"),
        Err(HandModelError::Invalid { .. })
    ));
}

#[test]
fn not_a_hand() {
    let e = error_of("name = \"x\"\n");
    assert!(
        e.contains("test.toml") && e.contains("missing field"),
        "{e}"
    );
}

#[test]
fn unknown_parent() {
    refused(
        "parent = \"fore_base\"",
        "parent = \"fore_bse\"",
        &[
            "\"fore_prox\"",
            "parent \"fore_bse\"",
            "no link has this name",
        ],
    );
}

#[test]
fn cycle() {
    // fore_base now hangs off fore_distal: fore_base → proximal → middle → distal → fore_base.
    refused(
        "name = \"fore_abd\"\nparent = \"palm\"",
        "name = \"fore_abd\"\nparent = \"fore_distal\"",
        &["cycle", "fore_"],
    );
}

#[test]
fn multiple_parents() {
    refused(
        "child = \"ring_base\"",
        "child = \"fore_base\"",
        &["\"ring_abd\"", "multiple parents"],
    );
}

#[test]
fn nan_value() {
    refused(
        "semi_axes = [0.0599, 0.0358, 0.0795]",
        "semi_axes = [0.0599, nan, 0.0795]",
        &["links[0] \"palm\": bodies[0].semi_axes", "finite"],
    );
    refused(
        "limits = [0.0, 1.57079633]",
        "limits = [0.0, inf]",
        &["\"thumb_rot\": limits", "finite"],
    );
}

#[test]
fn exponent_zero_and_three() {
    for bad in ["0.0", "3.0"] {
        refused(
            "exponents = [0.456, 0.545]",
            &format!("exponents = [{bad}, 0.545]"),
            &["links[0] \"palm\": bodies[0].exponents", "(0, 2]"],
        );
    }
}

#[test]
fn non_positive_semi_axis_and_zero_axis() {
    refused(
        "semi_axes = [0.0599, 0.0358, 0.0795]",
        "semi_axes = [0.0599, -0.0358, 0.0795]",
        &["> 0"],
    );
    refused(
        "axis = [0.0, -1.0, 0.0]",
        "axis = [0.0, 0.0, 0.0]",
        &["\"thumb_rot\": axis", "zero axis"],
    );
}

#[test]
fn limits_reversed() {
    refused(
        "limits = [0.0, 1.57079633]",
        "limits = [1.0, 0.5]",
        &["joints[0] \"thumb_rot\": limits [1.0, 0.5]: lower > upper"],
    );
}

#[test]
fn preshape_naming_a_missing_joint() {
    refused(
        "thumb_prox = 0.366519",
        "thumb_prx = 0.366519",
        &[
            "preshapes[0] \"paper_closed\": joints.thumb_prx",
            "no joint",
        ],
    );
}

#[test]
fn preshape_value_outside_limits() {
    refused(
        "thumb_prox = 0.366519",
        "thumb_prox = 2.5",
        &["joints.thumb_prox = 2.5", "outside the limits"],
    );
}

#[test]
fn mimic_problems() {
    refused(
        "mimic = { joint = \"thumb_mid\"",
        "mimic = { joint = \"thumb_md\"",
        &["mimic.joint \"thumb_md\""],
    );
    // fore_dist follows thumb_dist, which is itself coupled.
    refused(
        "mimic = { joint = \"fore_mid\"",
        "mimic = { joint = \"thumb_dist\"",
        &["mimic chains"],
    );
}

#[test]
fn duplicates_fingers_contact_zone() {
    for (from, to, part) in [
        (
            "name = \"ring_distal\"",
            "name = \"ring_middle\"",
            "duplicate name",
        ),
        (
            "joints = [\"ring_prox\", \"ring_mid\"]",
            "joints = [\"ring_prox\", \"ring_md\"]",
            "fingers[3] \"ring\".joints \"ring_md\"",
        ),
        (
            "link = \"middle_middle\"",
            "link = \"middle_mid\"",
            "contact_zone.link \"middle_mid\"",
        ),
        (
            "name = \"ring_distal\"\n",
            "name = \"ring_distal_2\"\n",
            "ring_distal",
        ),
    ] {
        refused(from, to, &[part]);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    /// Random bytes never panic.
    #[test]
    fn random_text_never_panics(s in "\\PC{0,400}") {
        let _ = HandModel::from_toml_str(&s, "random.toml");
    }

    /// Mutating one number of a valid file either still validates or gives an error naming
    /// the file; never a panic.
    #[test]
    fn mutated_numbers_never_panic(idx in 0usize..2000, v in prop_oneof![
        Just(f64::NAN), Just(f64::INFINITY), Just(0.0), Just(-1.0), Just(3.0), Just(1e300),
        -10.0f64..10.0,
    ]) {
        let text = sah_text();
        let spans: Vec<(usize, usize)> = {
            let b = text.as_bytes();
            let mut out = Vec::new();
            let mut i = 0;
            while i < b.len() {
                if b[i].is_ascii_digit() && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) {
                    let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
                    let mut e = i;
                    while e < b.len() && (b[e].is_ascii_digit() || b[e] == b'.' || b[e] == b'e' || b[e] == b'-') { e += 1; }
                    out.push((s, e));
                    i = e;
                } else { i += 1; }
            }
            out
        };
        let (s, e) = spans[idx % spans.len()];
        let lit = if v.is_nan() { "nan".to_string() } else if v.is_infinite() { "inf".to_string() } else { format!("{v:?}") };
        let mutated = format!("{}{}{}", &text[..s], lit, &text[e..]);
        if let Err(err) = HandModel::from_toml_str(&mutated, "mutated.toml") {
            prop_assert!(err.to_string().contains("mutated.toml"));
        }
    }

    /// Deleting a line never panics and any error names the file.
    #[test]
    fn deleted_line_never_panics(idx in 0usize..400) {
        let text = sah_text();
        let lines: Vec<&str> = text.lines().collect();
        let k = idx % lines.len();
        let mutated: String = lines.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, l)| format!("{l}\n")).collect();
        if let Err(err) = HandModel::from_toml_str(&mutated, "cut.toml") {
            prop_assert!(err.to_string().contains("cut.toml"));
        }
    }
}

/// Regression: unknown keys were ignored, so `type = "prismatic"` (before joints had a type)
/// or a misspelt key gave a different hand and exit 0. Each table now refuses them.
#[test]
fn unknown_keys_are_refused_naming_the_key_and_line() {
    let base = sah_text();
    for (from, to, key) in [
        (
            "name = \"sah\"",
            "name = \"sah\"\ncolour = \"red\"",
            "colour",
        ),
        (
            "parent = \"fore_base\"",
            "parent = \"fore_base\"\nlimit = [0.0, 1.0]",
            "limit",
        ),
        ("exponents = [", "exponent = 0.5\nexponents = [", "exponent"),
        ("[contact_zone]", "[contact_zone]\npalm = true", "palm"),
        (
            "links = [\"palm\", \"fore_proximal\"]",
            "links = [\"palm\", \"fore_proximal\"]\nwhy = \"knuckle\"",
            "why",
        ),
    ] {
        let t = replace_once(&base, from, to);
        let line = t
            .lines()
            .position(|l| l.trim_start().starts_with(&format!("{key} =")))
            .map(|i| i + 1)
            .expect("inserted line");
        let e = error_of(&t);
        assert!(e.contains(&format!("unknown field `{key}`")), "{e}");
        assert!(e.contains(&format!("line {line}")), "line {line}: {e}");
        assert!(e.contains("test.toml"), "{e}");
    }
    // A joint type the model does not have is refused, not read as revolute.
    refused(
        "parent = \"fore_base\"",
        "type = \"spherical\"\nparent = \"fore_base\"",
        &["spherical", "prismatic"],
    );
}

#[test]
fn joint_types_and_fixed_limits() {
    let base = sah_text();
    let t = replace_once(
        &base,
        "parent = \"fore_base\"",
        "type = \"continuous\"\nparent = \"fore_base\"",
    );
    let m = HandModel::from_toml_str(&t, "t").unwrap();
    assert!(m
        .joints
        .iter()
        .all(|j| j.kind == graspdb_schema::JointType::Revolute));
    refused(
        "parent = \"fore_base\"",
        "type = \"fixed\"\nparent = \"fore_base\"",
        &["fixed joint has limits [0, 0]"],
    );
}

/// A serial chain hand of `n` links (`l0` the root), one small body each, one revolute joint
/// between neighbours; `cycle` makes the root's child also the child of the last link.
fn chain_hand(n: usize) -> String {
    let mut t = String::from("name = \"chain\"\nroot = \"l0\"\n");
    for i in 0..n {
        t += &format!(
            "[[links]]\nname = \"l{i}\"\n[[links.bodies]]\nsemi_axes = [0.01, 0.01, 0.01]\n\
             exponents = [1.0, 1.0]\npose = {{ translation = [0.0, 0.0, 0.0], rotation = [0.0, \
             0.0, 0.0, 1.0] }}\n"
        );
    }
    for i in 1..n {
        t += &format!(
            "[[joints]]\nname = \"j{i}\"\nparent = \"l{}\"\nchild = \"l{i}\"\norigin = {{ \
             translation = [0.0, 0.0, 0.02], rotation = [0.0, 0.0, 0.0, 1.0] }}\naxis = [1.0, \
             0.0, 0.0]\nlimits = [-1.0, 1.0]\n",
            i - 1
        );
    }
    t += "[[preshapes]]\nname = \"zero\"\n[preshapes.joints]\n";
    t += "[contact_zone]\nlink = \"l0\"\npoint = [0.0, 0.0, 0.0]\npalmar = [0.0, 0.0, 1.0]\n";
    t
}

#[test]
fn a_long_chain_validates_and_a_huge_one_is_refused_without_grinding() {
    // At the limit: accepted (the O(n log n) check; it used to walk every link to the root
    // with a linear name search per step, O(n³)).
    let ok = chain_hand(graspdb_schema::hand::MAX_LINKS);
    let model = HandModel::from_toml_str(&ok, "chain.toml").unwrap();
    assert_eq!(model.links.len(), graspdb_schema::hand::MAX_LINKS);
    // 4000 links (the fault campaign's file took 44 s): refused, naming the count and limit.
    let e = error_of(&chain_hand(4000));
    assert!(
        e.contains("test.toml") && e.contains("4000 links") && e.contains("256"),
        "{e}"
    );
}

#[test]
fn a_cycle_at_the_end_of_a_long_chain_is_found() {
    // j1 hangs l1 under the last link instead of the root: l1..l199 form a loop that never
    // reaches the root.
    let n = 200;
    let mut t = chain_hand(n);
    t = t.replacen(
        "name = \"j1\"\nparent = \"l0\"",
        &format!("name = \"j1\"\nparent = \"l{}\"", n - 1),
        1,
    );
    let e = error_of(&t);
    assert!(e.contains("links[1] \"l1\"") && e.contains("cycle"), "{e}");
}
