//! Stopping a long job from outside, at a point where nothing finished is
//! lost.
//!
//! A terminal's Ctrl-C ends the `bodygen` process, and what a run has
//! finished is already on disk. An embedding cannot do that: the Python
//! package runs an experiment inside the interpreter, which only sees
//! KeyboardInterrupt between calls, so a run of an hour would ignore it for
//! an hour. The embedding runs the job on a thread of its own under an
//! [`Interrupt`] ([`Interrupt::watch`]) and raises it when the user asks;
//! the long loops call [`check`] between units of work (before each trial of
//! an experiment, after each executed control of a plan) and give up with
//! [`Error::Interrupted`], which the experiment's loop turns into a message
//! saying how many trials are finished and how to go on.
//!
//! The token is the job's thread's, not the process's: jobs on other threads
//! (the tests run side by side) are not stopped by it.

use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::Error;

/// A request to stop, shared between the job and whoever may ask.
#[derive(Clone, Debug, Default)]
pub struct Interrupt(Arc<AtomicBool>);

thread_local! {
    /// The token the job on this thread answers to, if any.
    static WATCHED: RefCell<Option<Interrupt>> = const { RefCell::new(None) };
}

impl Interrupt {
    /// A token nobody has raised yet.
    pub fn new() -> Interrupt {
        Interrupt::default()
    }

    /// Asks the job watching this token to stop at its next [`check`].
    pub fn request(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether [`Interrupt::request`] has been called.
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }

    /// Runs `job` on this thread with [`check`] answering to this token
    /// (the token watched before is restored after, also when `job` panics).
    pub fn watch<T>(&self, job: impl FnOnce() -> T) -> T {
        struct Restore(Option<Interrupt>);
        impl Drop for Restore {
            fn drop(&mut self) {
                let before = self.0.take();
                WATCHED.with(|w| *w.borrow_mut() = before);
            }
        }
        let before = WATCHED.with(|w| w.borrow_mut().replace(self.clone()));
        let _restore = Restore(before);
        job()
    }
}

/// [`Error::Interrupted`] when the token this thread's job watches has been
/// raised; nothing otherwise (also when no token is watched: the CLI).
pub fn check() -> Result<(), Error> {
    let raised = WATCHED.with(|w| w.borrow().as_ref().is_some_and(Interrupt::requested));
    if raised {
        Err(Error::Interrupted("interrupted".to_string()))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_answers_to_the_watched_token_only() {
        let token = Interrupt::new();
        assert!(check().is_ok(), "no token watched");
        token.watch(|| assert!(check().is_ok(), "not raised yet"));
        token.request();
        assert!(check().is_ok(), "raised, but not watched on this thread");
        let inside = token.watch(check);
        assert!(matches!(inside, Err(Error::Interrupted(_))), "{inside:?}");
        assert!(check().is_ok(), "the watch ended with the job");
        // Another thread's job does not see this thread's token.
        let other = std::thread::spawn(check).join().expect("the other thread");
        assert!(other.is_ok());
    }

    #[test]
    fn nested_watches_restore_the_outer_token() {
        let outer = Interrupt::new();
        let inner = Interrupt::new();
        outer.request();
        outer.watch(|| {
            inner.watch(|| assert!(check().is_ok(), "the inner token is not raised"));
            assert!(check().is_err(), "the outer token is watched again");
        });
    }
}
