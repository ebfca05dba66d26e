//! Ctrl-C (SIGINT) and SIGTERM for `sweep run`, delivered to the coordinator as
//! [`Msg::Interrupt`]: the one thing this program asks of tokio. A current-thread runtime on
//! its own thread waits for the signals; the handlers are installed before [`listen`]
//! returns, so a signal that arrives once jobs are running is never the default "terminate".

use std::sync::mpsc::Sender;

use crate::worker::Msg;

/// Installs the handlers and starts the thread that forwards each signal.
pub fn listen(tx: Sender<Msg>) -> std::io::Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()?;
    {
        let _context = rt.enter();
        #[cfg(unix)]
        {
            use tokio::signal::unix::{signal, SignalKind};
            for kind in [SignalKind::interrupt(), SignalKind::terminate()] {
                let mut stream = signal(kind)?;
                let tx = tx.clone();
                rt.spawn(async move {
                    while stream.recv().await.is_some() {
                        if tx.send(Msg::Interrupt).is_err() {
                            break;
                        }
                    }
                });
            }
        }
        #[cfg(not(unix))]
        {
            let mut stream = tokio::signal::windows::ctrl_c()?;
            rt.spawn(async move {
                while stream.recv().await.is_some() {
                    if tx.send(Msg::Interrupt).is_err() {
                        break;
                    }
                }
            });
        }
    }
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || rt.block_on(std::future::pending::<()>()))?;
    Ok(())
}
