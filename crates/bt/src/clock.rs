//! Time for timers (`Timeout`, `Delay`, `Sleep`) and the wake-up-aware sleep between ticks.

use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// `now + ms`, saturating: a huge `msec` from the XML means "never", not a panic.
pub(crate) fn deadline_after(now: Duration, ms: u64) -> Duration {
    now.checked_add(Duration::from_millis(ms)).unwrap_or(Duration::MAX)
}

enum ClockInner {
    Real(Instant),
    Manual(Mutex<Duration>),
}

/// The tree's time source: the wall clock, or a manual clock that only moves when told to
/// (deterministic tests and mock runs, where "sleeping" advances it instantly).
#[derive(Clone)]
pub struct Clock(Arc<ClockInner>);

impl std::fmt::Debug for Clock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Clock({}, {:?})", if self.is_manual() { "manual" } else { "real" }, self.now())
    }
}

impl Default for Clock {
    fn default() -> Self {
        Clock::real()
    }
}

impl Clock {
    /// The wall clock, starting now.
    pub fn real() -> Clock {
        Clock(Arc::new(ClockInner::Real(Instant::now())))
    }

    /// A manual clock at zero.
    pub fn manual() -> Clock {
        Clock(Arc::new(ClockInner::Manual(Mutex::new(Duration::ZERO))))
    }

    /// `true` for a manual clock.
    pub fn is_manual(&self) -> bool {
        matches!(*self.0, ClockInner::Manual(_))
    }

    /// Time since the clock started.
    pub fn now(&self) -> Duration {
        match &*self.0 {
            ClockInner::Real(start) => start.elapsed(),
            ClockInner::Manual(t) => *t.lock().unwrap_or_else(|p| p.into_inner()),
        }
    }

    /// Moves a manual clock forward (no effect on the real clock).
    pub fn advance(&self, by: Duration) {
        if let ClockInner::Manual(t) = &*self.0 {
            let mut now = t.lock().unwrap_or_else(|p| p.into_inner());
            *now = now.checked_add(by).unwrap_or(Duration::MAX);
        }
    }

    /// Sleeps `duration`, or less if `signal` is raised meanwhile. A manual clock just advances.
    pub fn sleep(&self, duration: Duration, signal: &WakeUpSignal) {
        match &*self.0 {
            ClockInner::Manual(_) => {
                signal.take();
                self.advance(duration);
            }
            ClockInner::Real(_) => {
                signal.wait_for(duration);
            }
        }
    }
}

/// A wake-up signal other threads (or timers) raise to cut the sleep between ticks short.
#[derive(Clone, Default)]
pub struct WakeUpSignal(Arc<(Mutex<bool>, Condvar)>);

impl std::fmt::Debug for WakeUpSignal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("WakeUpSignal")
    }
}

impl WakeUpSignal {
    /// Raises the signal.
    pub fn notify(&self) {
        let (flag, condvar) = &*self.0;
        *flag.lock().unwrap_or_else(|p| p.into_inner()) = true;
        condvar.notify_all();
    }

    /// Clears the signal; `true` if it was raised.
    pub fn take(&self) -> bool {
        let (flag, _) = &*self.0;
        std::mem::take(&mut *flag.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Waits until raised or `timeout` passes; clears it; `true` if it was raised.
    pub fn wait_for(&self, timeout: Duration) -> bool {
        let (flag, condvar) = &*self.0;
        let guard = flag.lock().unwrap_or_else(|p| p.into_inner());
        let (mut guard, _) =
            condvar.wait_timeout_while(guard, timeout, |raised| !*raised).unwrap_or_else(|p| p.into_inner());
        std::mem::take(&mut *guard)
    }
}
