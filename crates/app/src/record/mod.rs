//! Recording a run: every vector's r, θ, ṙ, ω, r̈, α and every joint's position, velocity and
//! acceleration per step (and, on request, the instant centres of chosen pairs of bodies), as CSV, as JSON, or as an MCAP recording that opens in Foxglove; and output
//! files written atomically (a temporary file renamed over the target on success), so that a failed run
//! never leaves a half file.

mod atomic;
mod centres;
mod csv;
mod forces;
mod json;
mod json_scene;
mod mcap;
mod number;
mod pipeline;
mod proto_scene;
mod proto_state;
mod recorder;

pub use atomic::{AtomicFile, read_input, write_atomic};
pub use centres::CentreColumns;
pub use csv::{CsvRecorder, csv_field};
pub use forces::{ForceColumns, POWER_TOLERANCE};
pub use json::{JsonRecorder, events_json, push_state_json, state_schema};
pub use json_scene::{push_scene_update, scene_update_schema};
pub use mcap::{McapEncoding, McapOptions, McapRecorder, SCENE_TOPIC, STATE_TOPIC};
pub use number::push_number;
pub use proto_scene::{SceneProto, scene_descriptor};
pub use proto_state::{STATE_MESSAGE, STATE_PROTO, push_state_proto, state_descriptor};
pub use recorder::{Recorder, columns, vector_info};

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use std::io::Write;

    use super::*;

    /// A file longer than the early-sync interval (synced on the way by a thread of its own) is
    /// committed whole, and the temporary is gone.
    #[test]
    fn a_long_file_synced_on_the_way_is_committed_whole() {
        let dir = std::env::temp_dir().join(format!("nbar-long-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("long.bin");
        let mut f = AtomicFile::create(&target).unwrap();
        let block = vec![7u8; 1 << 20];
        let blocks = 2 * (atomic::SYNC_EVERY >> 20) + 3;
        for _ in 0..blocks {
            f.write_all(&block).unwrap();
        }
        f.commit().unwrap();
        assert_eq!(std::fs::metadata(&target).unwrap().len(), blocks << 20);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "a temporary is left");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_uncommitted_file_leaves_the_old_one_intact() {
        let dir = std::env::temp_dir().join(format!("nbar-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.csv");
        std::fs::write(&target, "old").unwrap();
        {
            let mut f = AtomicFile::create(&target).unwrap();
            f.write_all(b"half a new fi").unwrap();
            // A failure here: dropped without commit.
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "the temporary file is removed"
        );
        write_atomic(&target, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn numbers_read_back_exactly() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -2.5,
            1e-20,
            6.02e23,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            1e15,
            1e16,
            123456.789e-10,
        ] {
            let mut s = String::new();
            push_number(&mut s, x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x} → {s}");
            assert_eq!(
                serde_json::from_str::<f64>(&s).unwrap().to_bits(),
                x.to_bits(),
                "{x} → {s}"
            );
        }
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("a.r"), "a.r");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
    }
}
