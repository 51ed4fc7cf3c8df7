//! The control socket's server side, inside `glide run`.

use std::future::Future;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::pin::Pin;
use std::sync::Arc;
use std::time::Duration;

use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::net::{UnixListener, UnixStream};

use super::path::current_uid;
use super::protocol::{parse_request, Request, Response, MAX_REQUEST_BYTES};
use crate::supervisor::SupervisionTree;

/// How long a client may take to send its request.
const READ_TIMEOUT: Duration = Duration::from_secs(5);

/// Carries out control requests.
pub trait ControlHandler: Send + Sync + 'static {
    /// Answer `req`.
    fn handle(&self, req: Request) -> Pin<Box<dyn Future<Output = Response> + Send + '_>>;
}

impl ControlHandler for SupervisionTree {
    fn handle(&self, req: Request) -> Pin<Box<dyn Future<Output = Response> + Send + '_>> {
        Box::pin(async move {
            match req {
                Request::Status => Response::status(self.status()),
                Request::Kill { path } => match self.kill(&path) {
                    Ok(()) => Response::done(),
                    Err(e) => Response::refused(e.to_string()),
                },
                Request::Reset => match self.reset().await {
                    Ok(()) => Response::done(),
                    Err(e) => Response::refused(e.to_string()),
                },
                Request::Hold => match self.hold().await {
                    Ok(()) => Response::done(),
                    Err(e) => Response::refused(e.to_string()),
                },
                Request::Engage => Response::refused("this vehicle has no drive-by-wire to engage"),
            }
        })
    }
}

/// Why the control socket could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum BindError {
    /// The runtime directory could not be created or read.
    #[error("runtime directory {path}: {source}")]
    RuntimeDir {
        /// The directory.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The runtime directory belongs to another user (someone could intercept requests).
    #[error("runtime directory {0} is not owned by this user")]
    NotOurs(PathBuf),
    /// A live process already answers on this socket (same fleet and vehicle running).
    #[error("{0}: another glide process is already running for this vehicle")]
    AlreadyRunning(PathBuf),
    /// Binding or setting permissions failed.
    #[error("control socket {path}: {source}")]
    Socket {
        /// The socket.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// The listening control socket; removed from the file system when dropped.
#[derive(Debug)]
pub struct ControlServer {
    path: PathBuf,
    task: tokio::task::JoinHandle<()>,
}

impl ControlServer {
    /// Listen on `path` (its directory is created `0700` if missing), answering with
    /// `handler`. Only connections from this process's user are served (SO_PEERCRED).
    pub fn bind(path: &Path, handler: Arc<dyn ControlHandler>) -> Result<Self, BindError> {
        let dir = path.parent().unwrap_or(Path::new("."));
        std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o700)
            .create(dir)
            .map_err(|source| BindError::RuntimeDir { path: dir.to_path_buf(), source })?;
        let meta =
            std::fs::metadata(dir).map_err(|source| BindError::RuntimeDir { path: dir.to_path_buf(), source })?;
        if meta.uid() != current_uid() {
            return Err(BindError::NotOurs(dir.to_path_buf()));
        }
        if path.exists() {
            if std::os::unix::net::UnixStream::connect(path).is_ok() {
                return Err(BindError::AlreadyRunning(path.to_path_buf()));
            }
            // Left by a process that died: nobody answers, take it over.
            let _ = std::fs::remove_file(path);
        }
        let socket_err = |source| BindError::Socket { path: path.to_path_buf(), source };
        let listener = UnixListener::bind(path).map_err(socket_err)?;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600)).map_err(socket_err)?;
        tracing::info!(socket = %path.display(), "control channel listening");
        let task = tokio::spawn(serve(listener, handler));
        Ok(Self { path: path.to_path_buf(), task })
    }

    /// The socket's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for ControlServer {
    fn drop(&mut self) {
        self.task.abort();
        let _ = std::fs::remove_file(&self.path);
    }
}

async fn serve(listener: UnixListener, handler: Arc<dyn ControlHandler>) {
    loop {
        match listener.accept().await {
            Ok((stream, _)) => {
                let handler = handler.clone();
                tokio::spawn(async move {
                    if let Err(e) = connection(stream, handler).await {
                        tracing::debug!(error = %e, "control connection ended");
                    }
                });
            }
            Err(e) => {
                tracing::warn!(error = %e, "control channel accept failed");
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        }
    }
}

async fn write_response(stream: &mut UnixStream, response: &Response) -> std::io::Result<()> {
    let mut line = serde_json::to_vec(response).map_err(std::io::Error::other)?;
    line.push(b'\n');
    stream.write_all(&line).await?;
    stream.shutdown().await
}

async fn connection(mut stream: UnixStream, handler: Arc<dyn ControlHandler>) -> std::io::Result<()> {
    let peer = stream.peer_cred()?;
    if peer.uid() != current_uid() {
        tracing::warn!(peer_uid = peer.uid(), "control request from another user refused");
        return write_response(&mut stream, &Response::refused("permission denied: not the same user")).await;
    }
    let mut line = Vec::new();
    let read = {
        let mut reader = BufReader::new((&mut stream).take(MAX_REQUEST_BYTES as u64 + 2));
        tokio::time::timeout(READ_TIMEOUT, reader.read_until(b'\n', &mut line)).await
    };
    let response = match read {
        Err(_) => Response::refused("request timed out"),
        Ok(Err(e)) => return Err(e),
        Ok(Ok(_)) => match parse_request(&line) {
            Ok(req) => {
                tracing::info!(request = ?req, "control request");
                handler.handle(req).await
            }
            Err(e) => Response::refused(e.to_string()),
        },
    };
    write_response(&mut stream, &response).await
}
