//! `graspdb list`: hands, preshapes, objects, counts and build parameters of a store.

use crate::out::outln;
use crate::store_args::StoreDir;
use graspdb_app::lookup;
use graspdb_query::index::RefusedRecord;
use graspdb_schema::timings::StageTimings;
use graspdb_store::reader::shown_name;
use graspdb_store::Store;
use serde_json::json;
use std::collections::BTreeMap;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    store: StoreDir,
    /// Print JSON: {"generation","store_id","hands":[{"name","preshapes"}],"objects":[{"name",
    /// "object_scale","grasps","stable","timings"}],"failed":[{"file","reason"}],"parameters"},
    /// "damaged_hands":[{"name","reason"}] (hand records that fail their checksum: not listed
    /// under "hands", their grasps not counted), "damaged_objects":[{"name","reason"}] (object
    /// records likewise: not listed under "objects"), "damaged_grasp_sets":[{"object","hand",
    /// "preshape","reason"}] (grasp records likewise: not counted); when any is non-empty the
    /// exit status is 1 and stderr names each with the store. Plus
    /// "build": the last build's {"wall_seconds","units_built","units_skipped","shard",
    /// "stages":[{"stage","seconds","items"}]} (stage seconds are thread time, summed over
    /// parallel work). An object's "timings" are the wall seconds of its last build per stage
    /// ("load", "descriptors", "hand_patch", "matching", "final_configuration", summed over its
    /// preshapes) and its "candidates", as `plan --json` reports them.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let store = Store::open(&a.store.dir)?;
    let meta = store.metadata()?;
    // A damaged record (hand, object or grasp set) costs only itself: the rest is listed, the
    // damage named.
    let lookup::StoredHands {
        intact: hands,
        damaged: damaged_hands,
        ..
    } = lookup::hands(&store);
    let (intact_objects, bad_objects) = store.objects_checked();
    let mut damaged_objects: Vec<RefusedRecord> =
        bad_objects.into_iter().map(RefusedRecord::from).collect();
    damaged_objects.sort();
    // One grasp set at a time: list only counts, and a large store's grasps need not all be
    // in memory at once. Grasps are counted for intact hands only, as a reader would serve
    // them; per object: grasps, stable grasps, and the units' stage timings.
    let mut counts: BTreeMap<String, (usize, usize, StageTimings)> = BTreeMap::new();
    let mut damaged_sets: Vec<[String; 4]> = Vec::new();
    store.for_each_grasp_set_checked(|r| match r {
        Ok(set) if hands.iter().any(|h| h.name == set.hand) => {
            let c = counts.entry(set.object).or_default();
            c.0 += set.grasps.len();
            c.1 += set.grasps.iter().filter(|g| g.is_stable()).count();
            c.2.accumulate(&set.timings);
        }
        Ok(_) => {}
        Err(d) => {
            let [o, h, p] = [d.object, d.hand, d.preshape].map(shown_name);
            damaged_sets.push([o, h, p, d.reason]);
        }
    });
    let dir = a.store.dir.display();
    let damage = damaged_hands
        .iter()
        .map(|RefusedRecord { name, reason }| (format!("hand {name:?}"), reason))
        .chain(
            damaged_objects
                .iter()
                .map(|RefusedRecord { name, reason }| (format!("object {name:?}"), reason)),
        )
        .chain(
            damaged_sets
                .iter()
                .map(|[o, h, p, reason]| (format!("the grasps of ({o}, {h}, {p})"), reason)),
        );
    let mut status = ExitCode::SUCCESS;
    for (what, reason) in damage {
        eprintln!(
            "graspdb list: {what} in {dir} is damaged and not listed: {reason}; `graspdb verify --store {dir}` shows the damage"
        );
        status = ExitCode::FAILURE;
    }
    let mut objects = Vec::new();
    for o in intact_objects {
        // The object's own stages (load, descriptors) plus those of each of its units.
        let (grasps, stable, units) = counts.get(&o.name).copied().unwrap_or_default();
        let mut timings = o.timings;
        timings.accumulate(&units);
        objects.push((o, grasps, stable, timings));
    }
    if a.json {
        let v = json!({
            "generation": store.generation(),
            "store_id": store.store_id().to_string(),
            "hands": hands.iter().map(|h| json!({
                "name": h.name,
                "preshapes": h.preshapes.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "objects": objects.iter().map(|(o, g, s, t)| json!({
                "name": o.name,
                "object_scale": o.object_scale,
                "grasps": g,
                "stable": s,
                "timings": t,
            })).collect::<Vec<_>>(),
            "damaged_hands": damaged_hands.iter().map(|RefusedRecord { name, reason }| json!({"name": name, "reason": reason})).collect::<Vec<_>>(),
            "damaged_objects": damaged_objects.iter().map(|RefusedRecord { name, reason }| json!({"name": name, "reason": reason})).collect::<Vec<_>>(),
            "damaged_grasp_sets": damaged_sets.iter().map(|[o, h, p, reason]| json!({"object": o, "hand": h, "preshape": p, "reason": reason})).collect::<Vec<_>>(),
            "failed": meta.failed.iter().map(|f| json!({"file": f.file, "reason": f.reason})).collect::<Vec<_>>(),
            "parameters": serde_json::to_value(&meta.parameters)?,
            "build": json!({
                "wall_seconds": meta.wall_seconds,
                "units_built": meta.units_built,
                "units_skipped": meta.units_skipped,
                "shard": meta.shard,
                "started_unix": meta.started_unix,
                "finished_unix": meta.finished_unix,
                "stages": serde_json::to_value(&meta.stages)?,
            }),
        });
        outln!("{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(status);
    }
    outln!(
        "store {} ({}) generation {} (schema {}, graspdb {})",
        a.store.dir.display(),
        store.store_id(),
        store.generation(),
        meta.schema_version,
        meta.builder_version
    )?;
    for h in &hands {
        let ps: Vec<&str> = h.preshapes.iter().map(|p| p.name.as_str()).collect();
        outln!("hand {}: preshapes {}", h.name, ps.join(", "))?;
    }
    for RefusedRecord { name, reason } in &damaged_hands {
        outln!("damaged hand {name}: {reason}")?;
    }
    for (o, g, s, t) in &objects {
        outln!(
            "object {}: scale {}, {} vertices, {} grasps ({} stable), built in {:.2} s ({} candidates)",
            o.name,
            o.object_scale,
            o.vertex_count,
            g,
            s,
            t.total(),
            t.candidates
        )?;
    }
    for RefusedRecord { name, reason } in &damaged_objects {
        outln!("damaged object {name}: {reason}")?;
    }
    for [o, h, p, reason] in &damaged_sets {
        outln!("damaged grasp set ({o}, {h}, {p}): {reason}")?;
    }
    for f in &meta.failed {
        outln!("failed {}: {}", f.file, f.reason)?;
    }
    outln!(
        "last build: {:.2} s, {} units built, {} skipped",
        meta.wall_seconds,
        meta.units_built,
        meta.units_skipped
    )?;
    for st in &meta.stages {
        outln!(
            "  stage {}: {:.3} s thread time, {} items",
            st.stage,
            st.seconds,
            st.items
        )?;
    }
    Ok(status)
}
