//! The fault hook on one way between two vehicles: a TCP relay on loopback that a vehicle's
//! `link.connect` names instead of its peer, and that can be cut (every connection dropped
//! and new ones refused) for a while, as a radio link fades.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use tokio::io::copy_bidirectional;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;

/// A relay to one vehicle's listen address.
#[derive(Clone)]
pub(crate) struct Proxy {
    cut: Arc<watch::Sender<bool>>,
}

impl Proxy {
    /// Relay connections to `listener` on to `target` until the returned handle is dropped.
    pub(crate) fn start(listener: std::net::TcpListener, target: SocketAddr) -> std::io::Result<Self> {
        listener.set_nonblocking(true)?;
        let listener = TcpListener::from_std(listener)?;
        let (cut, watch) = watch::channel(false);
        tokio::spawn(accept(listener, target, watch));
        Ok(Self { cut: Arc::new(cut) })
    }

    /// Cut the way for `how_long`: drop every connection now, refuse new ones meanwhile.
    pub(crate) async fn cut_for(&self, how_long: Duration) {
        self.cut.send_replace(true);
        tracing::warn!(?how_long, "fault: link cut");
        tokio::time::sleep(how_long).await;
        self.cut.send_replace(false);
        tracing::warn!("fault: link restored");
    }
}

async fn accept(listener: TcpListener, target: SocketAddr, cut: watch::Receiver<bool>) {
    loop {
        let Ok((inbound, _)) = listener.accept().await else { continue };
        if *cut.borrow() {
            drop(inbound);
            continue;
        }
        let mut cut = cut.clone();
        tokio::spawn(async move {
            let Ok(mut outbound) = TcpStream::connect(target).await else { return };
            let mut inbound = inbound;
            tokio::select! {
                _ = copy_bidirectional(&mut inbound, &mut outbound) => {}
                _ = cut.wait_for(|c| *c) => {}
            }
        });
    }
}
