//! Opening or creating the publish-subscribe services and their same-named event services.
//!
//! An existing service is used only if it has the settings the node would have created it with
//! ([`ServiceSettings::verify`]), so that whoever starts first (a subscriber, a tool, another
//! user's process) cannot change how the node's data flows.

use core::fmt::Debug;

use iceoryx2::node::{NodeState, NodeView as _};
use iceoryx2::prelude::{CallbackProgression, PortFactory as _, ServiceName, ZeroCopySend};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError,
};
use iceoryx2::service::port_factory::{event, publish_subscribe};

use super::{Ipc, IpcError, IpcNode, ServiceSettings};

pub(super) fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|_| IpcError::InvalidName {
        name: name.to_owned(),
    })
}

/// How often open-then-create is retried when another process races us creating the service.
const OPEN_OR_CREATE_ATTEMPTS: usize = 20;

/// Opens the publish-subscribe service `name` carrying `T`, or creates it with `settings`, and
/// refuses it ([`IpcError::Settings`]) if it was created with other settings.
pub fn open_or_create_pubsub<T>(
    node: &IpcNode,
    name: &str,
    settings: &ServiceSettings,
) -> Result<publish_subscribe::PortFactory<Ipc, T, ()>, IpcError>
where
    T: Debug + ZeroCopySend + 'static,
{
    let factory = open_or_create_unchecked::<T>(node, name, settings)?;
    match settings.verify::<T>(factory.static_config()) {
        Ok(()) => Ok(factory),
        Err(mismatch) => Err(IpcError::Settings {
            service: name.to_owned(),
            mismatch,
            held_by: other_processes_holding(&factory),
        }),
    }
}

/// Pids of the live processes other than this one that have the service open: whoever created
/// it with other settings, or keeps it alive since.
fn other_processes_holding<T>(factory: &publish_subscribe::PortFactory<Ipc, T, ()>) -> Vec<i32>
where
    T: Debug + ZeroCopySend + 'static,
{
    let own = std::process::id() as i32;
    let mut pids = Vec::new();
    // A hint only: if the nodes cannot be listed, the error names no pid.
    let _ = factory.nodes(|state| {
        if let NodeState::Alive(view) = state {
            if let Ok(pid) = view.id().pid::<Ipc>() {
                if pid.value() != own && !pids.contains(&pid.value()) {
                    pids.push(pid.value());
                }
            }
        }
        CallbackProgression::Continue
    });
    pids
}

/// Opens the service as it is or creates it with `settings`, retrying while another process
/// races us creating it.
fn open_or_create_unchecked<T>(
    node: &IpcNode,
    name: &str,
    settings: &ServiceSettings,
) -> Result<publish_subscribe::PortFactory<Ipc, T, ()>, IpcError>
where
    T: Debug + ZeroCopySend + 'static,
{
    let service = service_name(name)?;
    let payload = || {
        // SAFETY: `type_name` is unsafe only because an implementor could lie; the derive did not.
        unsafe { <T as ZeroCopySend>::type_name() }
    };
    for _ in 0..OPEN_OR_CREATE_ATTEMPTS {
        match node
            .service_builder(&service)
            .publish_subscribe::<T>()
            .open()
        {
            Ok(factory) => return Ok(factory),
            Err(PublishSubscribeOpenError::DoesNotExist) => {}
            Err(
                PublishSubscribeOpenError::IncompatibleTypes
                | PublishSubscribeOpenError::InvalidTypeDefinition,
            ) => {
                return Err(IpcError::PayloadMismatch {
                    service: name.to_owned(),
                    payload: payload(),
                })
            }
            // Being created right now by someone else: look again.
            Err(
                PublishSubscribeOpenError::HangsInCreation
                | PublishSubscribeOpenError::IsMarkedForDestruction,
            ) => continue,
            Err(reason) => {
                return Err(IpcError::Open {
                    service: name.to_owned(),
                    reason,
                })
            }
        }
        match node
            .service_builder(&service)
            .publish_subscribe::<T>()
            .max_publishers(settings.max_publishers)
            .max_subscribers(settings.max_subscribers)
            .subscriber_max_buffer_size(settings.subscriber_max_buffer_size)
            .max_nodes(settings.max_nodes)
            .history_size(settings.history_size)
            .subscriber_max_borrowed_samples(settings.subscriber_max_borrowed_samples)
            .enable_safe_overflow(settings.safe_overflow)
            .create()
        {
            Ok(factory) => return Ok(factory),
            Err(
                PublishSubscribeCreateError::AlreadyExists
                | PublishSubscribeCreateError::IsBeingCreatedByAnotherInstance,
            ) => continue,
            Err(reason) => {
                return Err(IpcError::Create {
                    service: name.to_owned(),
                    reason,
                })
            }
        }
    }
    Err(IpcError::InFlux {
        service: name.to_owned(),
    })
}

/// Opens or creates the event service of the same name as the publish-subscribe service `name`,
/// on which publishers notify after every send so that subscribers can sleep until data arrives.
pub fn open_or_create_event(
    node: &IpcNode,
    name: &str,
) -> Result<event::PortFactory<Ipc>, IpcError> {
    node.service_builder(&service_name(name)?)
        .event()
        .open_or_create()
        .map_err(|reason| IpcError::Event {
            service: name.to_owned(),
            reason,
        })
}
