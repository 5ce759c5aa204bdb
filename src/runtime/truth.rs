//! Sealing ground truth away from the people and the autonomy in the loop (DESIGN §2: "ground
//! truth is read only by the plant and by the metrics").
//!
//! The trial runner keeps every ground-truth quantity it reads from the plant (the door's
//! state) in a [`GroundTruth`] and calls the operator and the assistance inside [`sealed`]:
//! a read of any [`GroundTruth`] while sealed panics. What they may see is handed to them as
//! plain values built before the call (the operator's displayed scene, the perception estimate,
//! the robot's own measured state), so a trial that runs to its end proves that neither reached
//! for the truth on its own.

use std::cell::Cell;

thread_local! {
    static SEALED: Cell<bool> = const { Cell::new(false) };
    static SEALED_CALLS: Cell<u64> = const { Cell::new(0) };
}

/// How many calls this thread has run [`sealed`] (a test's proof that a runner seals).
pub fn sealed_calls() -> u64 {
    SEALED_CALLS.with(Cell::get)
}

/// A ground-truth value that only the plant's side of the runner and the metrics may read.
#[derive(Debug, Clone)]
pub struct GroundTruth<T>(T);

impl<T> GroundTruth<T> {
    pub fn new(value: T) -> Self {
        GroundTruth(value)
    }

    /// The value.
    ///
    /// # Panics
    /// Inside [`sealed`]: whoever reads it there is not allowed to.
    pub fn get(&self) -> &T {
        assert!(
            !SEALED.with(Cell::get),
            "ground truth read by the operator or the assistance"
        );
        &self.0
    }

    /// Replaces the value (the plant's side, after a step).
    pub fn set(&mut self, value: T) {
        assert!(
            !SEALED.with(Cell::get),
            "ground truth written by the operator or the assistance"
        );
        self.0 = value;
    }
}

/// Runs `f` with every [`GroundTruth`] of this thread sealed.
pub fn sealed<R>(f: impl FnOnce() -> R) -> R {
    struct Unseal(bool);
    impl Drop for Unseal {
        fn drop(&mut self) {
            SEALED.with(|s| s.set(self.0));
        }
    }
    let _unseal = Unseal(SEALED.with(|s| s.replace(true)));
    SEALED_CALLS.with(|c| c.set(c.get() + 1));
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truth_reads_outside_the_seal() {
        let truth = GroundTruth::new(3);
        assert_eq!(*truth.get(), 3);
        let inside = sealed(|| 4);
        assert_eq!(inside, 4);
        assert_eq!(*truth.get(), 3, "the seal is lifted after the call");
    }

    #[test]
    #[should_panic(expected = "ground truth read by the operator or the assistance")]
    fn truth_read_inside_the_seal_panics() {
        let truth = GroundTruth::new(3);
        sealed(|| *truth.get());
    }

    #[test]
    fn seal_is_lifted_after_a_panic_inside() {
        let truth = GroundTruth::new(1);
        let caught = std::panic::catch_unwind(|| sealed(|| panic!("inside")));
        assert!(caught.is_err());
        assert_eq!(*truth.get(), 1);
    }
}
