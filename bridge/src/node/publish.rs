//! `kehastus node`: a source run on a sensor PC (the bridge's own supervised sources: a Kinect
//! v2, an Azure Kinect or Femto, a webcam through the node's own camera page, the demo or a
//! take) and each of its frames sent to the show's bridge, signed, with what its sensor sees,
//! the newest only (a frame the network cannot take at once is dropped, never queued), with a
//! presence token while it runs.

use std::time::Duration;

use shared::source::SourceChoice;

use super::link::{self, LinkOptions};
use super::wire::{self, NodeKey, NodeMessage};
use crate::source;
use crate::source::camera::feed::CameraFeeds;

/// What a node runs.
#[derive(Clone, Debug)]
pub struct NodeOptions {
    /// Its name on the dashboard and in its keys.
    pub name: String,
    /// Its source.
    pub source: SourceChoice,
    /// Where takes named by the source are.
    pub takes_dir: std::path::PathBuf,
    /// The show's node key.
    pub key: NodeKey,
    /// The link.
    pub link: LinkOptions,
    /// A replay plays in step with the wall clock (several nodes replaying one show's views).
    pub in_step: bool,
    /// What its sensor sees, as every frame tells the bridge.
    pub view: shared::nodes::SensorView,
    /// Where the sensors' libraries are.
    pub sensors: source::SensorOptions,
    /// With a webcam: where its camera page is served (a loopback address), and the pages.
    pub camera_page: Option<(std::net::SocketAddr, std::path::PathBuf)>,
}

/// The node's source, opened anew after every failure.
fn backend(options: &NodeOptions, cameras: &CameraFeeds) -> Box<dyn source::Backend> {
    match &options.source {
        SourceChoice::File { path, .. } if options.in_step => {
            Box::new(source::replay::ReplayBackend {
                path: path.into(),
                speed: 1.0,
                looped: true,
                start_s: 0.0,
                in_step: true,
            })
        }
        choice => {
            source::choose::backend_for(choice, &options.takes_dir, &options.sensors, cameras)
        }
    }
}

/// Runs the node until `stop` resolves; `Err` when it cannot start.
pub async fn run(options: NodeOptions, stop: impl Future<Output = ()>) -> Result<(), String> {
    shared::names::validate_node_name(&options.name)?;
    options.source.validate()?;
    options.view.check()?;
    let session = zenoh::open(link::config(&options.link)?)
        .await
        .map_err(|err| format!("cannot open the node link: {err}"))?;
    let _presence = session
        .liveliness()
        .declare_token(link::presence_key(&options.key, &options.name))
        .await
        .map_err(|err| format!("cannot declare the node's presence: {err}"))?;
    let publisher = session
        .declare_publisher(link::bodies_key(&options.key, &options.name))
        .congestion_control(zenoh::qos::CongestionControl::Drop)
        .priority(zenoh::qos::Priority::RealTime)
        .express(true)
        .await
        .map_err(|err| format!("cannot send the node's frames: {err}"))?;
    let cameras = CameraFeeds::default();
    let _camera_page = match (&options.source, &options.camera_page) {
        (SourceChoice::Cameras { .. }, Some((listen, www_dir))) => {
            let page =
                super::camera_page::serve(*listen, www_dir, cameras.clone(), &options.name).await?;
            tracing::info!(
                "node {:?}: open http://localhost:{}/camera in a browser on this PC and allow \
                 the camera",
                options.name,
                page.addr.port()
            );
            Some(page)
        }
        (SourceChoice::Cameras { .. }, None) => {
            return Err("a webcam node needs its camera page's address".to_owned());
        }
        _ => None,
    };
    let mut feed = source::spawn(backend(&options, &cameras))
        .map_err(|err| format!("cannot start the source: {err}"))?;
    tracing::info!(
        "node {:?}: sending {} as {}",
        options.name,
        options.source.label(),
        link::bodies_key(&options.key, &options.name)
    );
    tokio::pin!(stop);
    let mut sequence = 0u64;
    loop {
        let frame = tokio::select! {
            () = &mut stop => break,
            frame = feed.frames.recv() => frame,
        };
        let Some(frame) = frame else {
            // The source's thread is gone: start it again, as the bridge does.
            tokio::time::sleep(Duration::from_millis(250)).await;
            feed = source::spawn(backend(&options, &cameras))
                .map_err(|err| format!("cannot start the source: {err}"))?;
            continue;
        };
        let message = NodeMessage {
            node: options.name.clone(),
            sequence,
            sent_unix_micros: crate::time::unix_time_micros(),
            view: options.view,
            frame,
        };
        sequence += 1;
        match wire::encode(&message, &options.key) {
            Ok(bytes) => {
                if let Err(err) = publisher.put(bytes).await {
                    tracing::warn!("node {:?}: a frame was not sent: {err}", options.name);
                }
            }
            Err(why) => tracing::warn!("node {:?}: a frame was not sent: {why}", options.name),
        }
    }
    session.close().await.ok();
    Ok(())
}
