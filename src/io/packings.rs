//! A study's packings on disk: `DIR/packings/KEY.bin`, one per `packing_key`, framed like a
//! checkpoint (magic, version, length, checksum; postcard inside) and written atomically, so
//! that the runs of a sweep, a REV study or a gap diagnosis that share a packing build it once.
//! A file that is missing, truncated, corrupted or of another version is not an error: the
//! packing is built again and the file rewritten.

use crate::io::checkpoint::{frame, unframe};
use crate::lab_test::packed::{Packed, PackingStore, PACKED_VERSION};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"RDEMPACK";

/// The packings folder of a study.
pub struct PackingDir {
    dir: PathBuf,
}

impl PackingDir {
    /// `study/packings`.
    pub fn of_study(study: &Path) -> Self {
        Self {
            dir: study.join("packings"),
        }
    }

    fn path(&self, key: u64) -> PathBuf {
        self.dir.join(format!("{key:016x}.bin"))
    }
}

impl PackingStore for PackingDir {
    fn load(&self, key: u64) -> Option<Packed> {
        let bytes = std::fs::read(self.path(key)).ok()?;
        let payload = unframe(&bytes, "packing", MAGIC, PACKED_VERSION).ok()?;
        postcard::from_bytes(payload).ok()
    }

    fn save(&self, key: u64, packed: &Packed) {
        let Ok(payload) = postcard::to_allocvec(packed) else {
            return;
        };
        let path = self.path(key);
        // A unique staging name: two runs that built the same packing at once both rename a
        // whole file over it.
        let thread = format!("{:?}", std::thread::current().id());
        let thread: String = thread.chars().filter(char::is_ascii_digit).collect();
        let tmp = self.dir.join(format!(
            "{key:016x}.{}-{thread}.partial",
            std::process::id()
        ));
        let saved = std::fs::create_dir_all(&self.dir)
            .and_then(|_| std::fs::write(&tmp, frame(MAGIC, PACKED_VERSION, &payload)))
            .and_then(|_| std::fs::rename(&tmp, &path));
        if saved.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
    }
}
