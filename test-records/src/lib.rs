//! Defaults for the records tests write through the store API, so that each test states only
//! the fields it is about:
//!
//! ```
//! use graspdb_schema::ObjectRecord;
//! let rec = ObjectRecord { object_scale: 0.5, ..graspdb_test_records::object_record("cube") };
//! assert_eq!((rec.name.as_str(), rec.object_scale), ("cube", 0.5));
//! ```
//!
//! One module per record: objects, hands, grasps, build metadata.

pub mod grasp;
pub mod hand;
pub mod metadata;
pub mod object;

pub use grasp::{contact, grasp, grasp_set};
pub use hand::{duo_hand, palm_hand, preshapes};
pub use metadata::metadata;
pub use object::object_record;
