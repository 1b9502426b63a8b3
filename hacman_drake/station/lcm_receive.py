"""An LCM subscriber that survives bad packets and stamps each message with its receive time.

Drake's LcmSubscriberSystem decodes inside its update event, so one malformed, truncated or
wrong-type packet raises there on every later AdvanceTo and the diagram is wedged for good. This
system decodes each packet itself: a packet that does not decode is counted, logged and dropped,
and the last good message stays. It also records *when* the last good message arrived on the
station's clock (the context time), so staleness can be judged without trusting the sender's
timestamps.

As in Drake's subscriber, packets wait in a system-held inbox until the next periodic update
(LcmInterfaceSystem hands them over while the simulator advances); the decoded message, its
receive time and the counters live in the context.
"""

from __future__ import annotations

import dataclasses as dc
import logging
import threading

from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State

_log = logging.getLogger(__name__)


@dc.dataclass(frozen=True)
class Received:
    """What the subscriber holds in its context: the last good packet and the counts."""

    data: bytes | None = None  # the last packet that decoded, or None before the first
    receive_time: float = float("-inf")  # station clock (context time) when it was taken in
    good: int = 0
    bad: int = 0
    last_error: str = ""


class SafeLcmSubscriber(LeafSystem):
    """Subscribes to `channel`; outputs the last good `lcm_type` message and when it arrived.

    Output ports: `message` (the decoded message, the type's default before the first),
    `receive_time` (s, -inf before the first), `bad_messages` (count of dropped packets) and
    `diagnostics` (the last decode error, "" if none).
    """

    def __init__(self, channel: str, lcm_type, lcm: DrakeLcmInterface, period: float):
        super().__init__()
        self._channel, self._type = channel, lcm_type
        self._inbox: list[bytes] = []
        self._lock = threading.Lock()
        lcm.Subscribe(channel, self._on_packet)
        self._state = self.DeclareAbstractState(AbstractValue.Make(Received()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._take_in)
        self.DeclareAbstractOutputPort("message", lambda: AbstractValue.Make(lcm_type()), self._calc_message)
        self.DeclareVectorOutputPort("receive_time", BasicVector(1), lambda c, o: o.SetAtIndex(0, self.received(c).receive_time))
        self.DeclareVectorOutputPort("bad_messages", BasicVector(1), lambda c, o: o.SetAtIndex(0, self.received(c).bad))
        self.DeclareAbstractOutputPort("diagnostics", lambda: AbstractValue.Make(""), lambda c, o: o.set_value(self.received(c).last_error))

    def _on_packet(self, data: bytes) -> None:
        # Called from LCM's C handler: must not raise, so it only queues the bytes.
        with self._lock:
            self._inbox.append(bytes(data))

    def received(self, context: Context) -> Received:
        return context.get_abstract_state(self._state).get_value()

    def _take_in(self, context: Context, state: State) -> None:
        with self._lock:
            packets, self._inbox = self._inbox, []
        if not packets:
            return
        rec = self.received(context)
        data, t, good, bad, err = rec.data, rec.receive_time, rec.good, rec.bad, rec.last_error
        for packet in packets:
            try:
                self._type.decode(packet)
            except Exception as exc:  # noqa: BLE001 - any decode failure is a bad packet, never fatal
                bad += 1
                err = f"{self._channel}: dropped undecodable packet ({len(packet)} bytes, {type(exc).__name__}: {exc})"
                _log.warning("%s; %d dropped so far", err, bad)
                continue
            data, t, good = packet, context.get_time(), good + 1
        state.get_mutable_abstract_state(self._state).set_value(Received(data, t, good, bad, err))

    def _calc_message(self, context: Context, output) -> None:
        data = self.received(context).data
        output.set_value(self._type() if data is None else self._type.decode(data))
