//! A TCP proxy between two peers that cuts every connection through it, and refuses new
//! ones, while it is cut.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;

/// A running proxy to `127.0.0.1:<target>`.
pub struct Proxy {
    /// The port it listens on.
    pub port: u16,
    cut: watch::Sender<bool>,
    /// Connections it has carried.
    pub connections: Arc<AtomicU64>,
}

impl Proxy {
    pub async fn start(target: u16) -> Proxy {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let port = listener.local_addr().unwrap().port();
        let (cut, cut_rx) = watch::channel(false);
        let connections = Arc::new(AtomicU64::new(0));
        let count = connections.clone();
        tokio::spawn(async move {
            loop {
                let Ok((inbound, _)) = listener.accept().await else { return };
                if *cut_rx.borrow() {
                    drop(inbound);
                    continue;
                }
                count.fetch_add(1, Ordering::Relaxed);
                tokio::spawn(pipe(inbound, target, cut_rx.clone()));
            }
        });
        Proxy { port, cut, connections }
    }

    /// Cut every connection (and refuse new ones) or restore.
    pub fn set_cut(&self, cut: bool) {
        self.cut.send_replace(cut);
    }
}

async fn pipe(mut inbound: TcpStream, target: u16, mut cut: watch::Receiver<bool>) {
    let Ok(mut outbound) = TcpStream::connect(("127.0.0.1", target)).await else { return };
    // A proxy dropped without a cut leaves its connections be.
    let cut = async {
        if cut.wait_for(|c| *c).await.is_err() {
            std::future::pending::<()>().await;
        }
    };
    tokio::select! {
        _ = tokio::io::copy_bidirectional(&mut inbound, &mut outbound) => {}
        () = cut => {}
    }
}
