//! A TCP proxy between two peers that cuts every connection through it, and refuses new
//! ones, while it is cut.

use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;

/// A running proxy to `127.0.0.1:<target>`.
pub(crate) struct Proxy {
    /// The port it listens on.
    pub(crate) port: u16,
    cut: watch::Sender<bool>,
}

impl Proxy {
    /// A proxy listening on a free loopback port.
    pub(crate) async fn start(target: u16) -> Proxy {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let port = listener.local_addr().unwrap().port();
        let (cut, cut_rx) = watch::channel(false);
        tokio::spawn(async move {
            loop {
                let Ok((inbound, _)) = listener.accept().await else { return };
                if *cut_rx.borrow() {
                    drop(inbound);
                    continue;
                }
                tokio::spawn(pipe(inbound, target, cut_rx.clone()));
            }
        });
        Proxy { port, cut }
    }

    /// Cut every connection (and refuse new ones) or restore.
    pub(crate) fn set_cut(&self, cut: bool) {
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
