//! A send's receipt: resolves once the message is durable on the sending vehicle.

use tokio::sync::watch;

use super::LinkError;

/// Resolves when a message handed to [`super::Link::send_with_receipt`] is durable (or
/// could not be made so). Cloning shares it.
#[derive(Debug, Clone)]
pub struct LinkReceipt {
    rx: watch::Receiver<Option<Result<(), LinkError>>>,
}

/// The side that resolves a [`LinkReceipt`].
#[derive(Debug)]
pub struct LinkReceiptResolver {
    tx: watch::Sender<Option<Result<(), LinkError>>>,
}

impl LinkReceipt {
    /// A receipt and the resolver that completes it.
    pub fn pending() -> (LinkReceipt, LinkReceiptResolver) {
        let (tx, rx) = watch::channel(None);
        (LinkReceipt { rx }, LinkReceiptResolver { tx })
    }

    /// A receipt already resolved with `result`.
    pub fn ready(result: Result<(), LinkError>) -> LinkReceipt {
        LinkReceipt { rx: watch::channel(Some(result)).1 }
    }

    /// The outcome, if it is known yet.
    pub fn try_result(&self) -> Option<Result<(), LinkError>> {
        self.rx.borrow().clone()
    }

    /// Wait for the outcome; a resolver dropped unresolved reads as [`LinkError::Closed`].
    pub async fn durable(&mut self) -> Result<(), LinkError> {
        let resolved = match self.rx.wait_for(Option::is_some).await {
            Ok(state) => state.clone(),
            Err(_) => None,
        };
        // A dropped resolver may still have resolved first.
        resolved.or_else(|| self.rx.borrow().clone()).unwrap_or(Err(LinkError::Closed))
    }
}

impl LinkReceiptResolver {
    /// Complete the receipt (callable from any thread, never blocks).
    pub fn resolve(self, result: Result<(), LinkError>) {
        self.tx.send_replace(Some(result));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn resolves_once_and_a_dropped_resolver_reads_closed() {
        let (mut receipt, resolver) = LinkReceipt::pending();
        assert_eq!(receipt.try_result(), None);
        let waiter = tokio::spawn({
            let mut r = receipt.clone();
            async move { r.durable().await }
        });
        resolver.resolve(Ok(()));
        assert_eq!(waiter.await.unwrap(), Ok(()));
        assert_eq!(receipt.durable().await, Ok(()));
        let (mut receipt, resolver) = LinkReceipt::pending();
        drop(resolver);
        assert_eq!(receipt.durable().await, Err(LinkError::Closed));
        assert_eq!(LinkReceipt::ready(Err(LinkError::Closed)).try_result(), Some(Err(LinkError::Closed)));
    }
}
