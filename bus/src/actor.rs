//! Delivery into actix actors.
//!
//! Bus handlers run on the thread that delivers (the in-process bus's publisher, the LCM
//! handle thread, Zenoh's delivery thread); they hand each decoded message to the actor's mailbox with
//! `Recipient::do_send`, which never blocks. So an actor's runtime (actix runs each Arbiter on
//! a current-thread tokio runtime) never waits on bus I/O.

use std::sync::Arc;

use actix::{Message as ActixMessage, Recipient};
use lcmtypes::Message;

use crate::{Bus, BusError, BusExt, ChannelStats, Subscription, TypedReceived};

/// A decoded bus message, as an actix message.
#[derive(Debug, Clone)]
pub struct Delivery<M>(pub TypedReceived<M>);

impl<M: 'static> ActixMessage for Delivery<M> {
    type Result = ();
}

/// Subscribes `recipient` to every message on channels matching `pattern`, decoded as `M`.
/// Messages that do not decode are counted in `stats` and never reach the actor.
pub fn subscribe<M>(
    bus: &dyn Bus,
    pattern: &str,
    stats: Arc<ChannelStats>,
    recipient: Recipient<Delivery<M>>,
) -> Result<Subscription, BusError>
where
    M: Message + Send + 'static,
{
    bus.subscribe_msg::<M, _>(pattern, stats, move |m| recipient.do_send(Delivery(m)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::InprocBus;
    use actix::{Actor, Context, Handler};
    use lcmtypes::selfother::Contingency;
    use std::sync::mpsc;

    struct Probe(mpsc::Sender<f64>);
    impl Actor for Probe {
        type Context = Context<Self>;
    }
    impl Handler<Delivery<Contingency>> for Probe {
        type Result = ();
        fn handle(&mut self, d: Delivery<Contingency>, _: &mut Context<Self>) {
            self.0.send(d.0.msg.p_contingent).unwrap();
        }
    }

    #[test]
    fn messages_reach_the_actor() {
        let (tx, rx) = mpsc::channel();
        let bus = InprocBus::new("inproc");
        let stats = ChannelStats::new();
        let sys = actix::System::new();
        let sub = sys.block_on(async {
            let addr = Probe(tx).start();
            let sub = subscribe::<Contingency>(&*bus, "C", stats, addr.recipient()).unwrap();
            bus.publish_msg(
                "C",
                &Contingency {
                    p_contingent: 0.5,
                    ..Default::default()
                },
            )
            .unwrap();
            sub
        });
        sys.block_on(async {
            for _ in 0..500 {
                if let Ok(v) = rx.try_recv() {
                    assert_eq!(v, 0.5);
                    return;
                }
                actix::clock::sleep(std::time::Duration::from_millis(10)).await;
            }
            panic!("the actor never got the message");
        });
        drop(sub);
    }
}
