//! A receipt: resolves when what it was handed for is durable.

use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

use super::error::StoreError;

#[derive(Debug, Default)]
struct Shared {
    state: Mutex<Option<Result<(), StoreError>>>,
    ready: Condvar,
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
    let mut state = shared.state.lock().unwrap_or_else(|p| p.into_inner());
    *state = Some(result);
    shared.ready.notify_all();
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
}
