//! A receipt: resolves when what it was handed for is durable.

use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

use super::error::StoreError;

/// Called once with a receipt's outcome, on whichever thread resolves it.
type Callback = Box<dyn FnOnce(Result<(), StoreError>) + Send>;

#[derive(Default)]
struct Shared {
    state: Mutex<Option<Result<(), StoreError>>>,
    callbacks: Mutex<Vec<Callback>>,
    ready: Condvar,
}

impl std::fmt::Debug for Shared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shared").field("state", &*self.state.lock().unwrap_or_else(|p| p.into_inner())).finish()
    }
}

/// Resolves once the store's writer has committed (durably) the write it was issued for,
/// or has failed to. Cloning shares it; waiting never holds the store.
#[derive(Debug, Clone, Default)]
pub struct Receipt(Arc<Shared>);

impl Receipt {
    pub(super) fn new() -> (Receipt, Resolver) {
        let receipt = Receipt::default();
        let resolver = Resolver(Some(receipt.0.clone()));
        (receipt, resolver)
    }

    fn lock(&self) -> MutexGuard<'_, Option<Result<(), StoreError>>> {
        self.0.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The outcome, if it is known yet.
    pub fn try_result(&self) -> Option<Result<(), StoreError>> {
        self.lock().clone()
    }

    /// True once the write is durable.
    pub fn is_durable(&self) -> bool {
        matches!(*self.lock(), Some(Ok(())))
    }

    /// Block until the outcome is known.
    pub fn wait(&self) -> Result<(), StoreError> {
        let mut state = self.lock();
        loop {
            if let Some(result) = state.clone() {
                return result;
            }
            state = self.0.ready.wait(state).unwrap_or_else(|p| p.into_inner());
        }
    }

    /// Call `f` with the outcome once it is known: at once (on this thread) if it already
    /// is, otherwise on the store's writer thread right after the commit. `f` must not
    /// block: it is how an async shell learns of durability without a thread per receipt.
    pub fn on_resolved(&self, f: impl FnOnce(Result<(), StoreError>) + Send + 'static) {
        let mut callbacks = self.0.callbacks.lock().unwrap_or_else(|p| p.into_inner());
        // Read the outcome under the callbacks' lock: `finish` takes it before running them.
        match self.try_result() {
            Some(result) => {
                drop(callbacks);
                f(result);
            }
            None => callbacks.push(Box::new(f)),
        }
    }

    /// Block until the outcome is known or `timeout` passes.
    pub fn wait_timeout(&self, timeout: Duration) -> Option<Result<(), StoreError>> {
        let state = self.lock();
        let (state, _) =
            self.0.ready.wait_timeout_while(state, timeout, |s| s.is_none()).unwrap_or_else(|p| p.into_inner());
        state.clone()
    }
}

/// The writer's side of a receipt. Dropped unresolved, it resolves as [`StoreError::Closed`].
#[derive(Debug)]
pub(super) struct Resolver(Option<Arc<Shared>>);

impl Resolver {
    pub(super) fn resolve(mut self, result: Result<(), StoreError>) {
        if let Some(shared) = self.0.take() {
            finish(&shared, result);
        }
    }
}

impl Drop for Resolver {
    fn drop(&mut self) {
        if let Some(shared) = self.0.take() {
            finish(&shared, Err(StoreError::Closed));
        }
    }
}

fn finish(shared: &Shared, result: Result<(), StoreError>) {
    let callbacks = {
        let mut callbacks = shared.callbacks.lock().unwrap_or_else(|p| p.into_inner());
        let mut state = shared.state.lock().unwrap_or_else(|p| p.into_inner());
        *state = Some(result.clone());
        shared.ready.notify_all();
        std::mem::take(&mut *callbacks)
    };
    for f in callbacks {
        f(result.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_once_and_a_dropped_resolver_reports_closed() {
        let (receipt, resolver) = Receipt::new();
        assert_eq!(receipt.try_result(), None);
        assert_eq!(receipt.wait_timeout(Duration::from_millis(1)), None);
        let waiter = {
            let receipt = receipt.clone();
            std::thread::spawn(move || receipt.wait())
        };
        resolver.resolve(Ok(()));
        assert_eq!(waiter.join().unwrap(), Ok(()));
        assert!(receipt.is_durable());

        let (receipt, resolver) = Receipt::new();
        drop(resolver);
        assert_eq!(receipt.wait(), Err(StoreError::Closed));
    }

    #[test]
    fn callbacks_run_once_whether_registered_before_or_after_resolution() {
        let (tx, rx) = std::sync::mpsc::channel();
        let (receipt, resolver) = Receipt::new();
        let early = tx.clone();
        receipt.on_resolved(move |r| early.send(("before", r)).unwrap());
        assert!(rx.try_recv().is_err(), "nothing before the commit");
        resolver.resolve(Ok(()));
        receipt.on_resolved(move |r| tx.send(("after", r)).unwrap());
        let got: Vec<_> = rx.try_iter().collect();
        assert_eq!(got, vec![("before", Ok(())), ("after", Ok(()))]);
    }
}
