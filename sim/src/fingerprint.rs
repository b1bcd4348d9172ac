//! Fingerprints of results: FNV-1a over a value's serde form.
//!
//! The form is the JSON text serde_json writes (the text `report.json` and `records.jsonl`
//! hold), which prints every finite f64 exactly (the shortest text that reads back to the same
//! bits), so a fingerprint covers every field a result serialises, in the order it serialises
//! them, with no hand-kept list of fields to fall out of step. Non-finite numbers print as
//! `null` (the soak counts them as failures). Callers strip the wall-clock measurements first
//! (`without_timing`): they are the only part of a result that may differ between runs.

use sarbox_planner::hash::Fnv;
use serde::Serialize;

/// FNV-1a of `value`'s JSON text.
pub fn fingerprint<T: Serialize + ?Sized>(value: &T) -> u64 {
    let mut w = FnvWriter(Fnv::new());
    // Writing into a hasher cannot fail, and every result type serialises to JSON (it is
    // written to the results files that way).
    let _ = serde_json::to_writer(&mut w, value);
    w.0.finish()
}

/// An `io::Write` that feeds an FNV-1a hasher.
struct FnvWriter(Fnv);

impl std::io::Write for FnvWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.bytes(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct R {
        a: f64,
        b: Vec<u32>,
    }

    #[test]
    fn every_field_and_every_bit_counts() {
        let base = fingerprint(&R { a: 0.1, b: vec![1, 2] });
        assert_eq!(base, fingerprint(&R { a: 0.1, b: vec![1, 2] }));
        assert_ne!(base, fingerprint(&R { a: f64::from_bits(0.1f64.to_bits() + 1), b: vec![1, 2] }), "one ulp moves it");
        assert_ne!(base, fingerprint(&R { a: 0.1, b: vec![1, 2, 0] }));
        assert_ne!(base, fingerprint(&R { a: 0.1, b: vec![2, 1] }));
        assert_ne!(fingerprint(&0.0f64), fingerprint(&-0.0f64));
    }
}
