"""MAVLink 2 message signing for the autopilot's links (optional, ``--signing-key FILE``).

The key file and the check of incoming frames are the wire's (:mod:`mavwire.signing`, shared with the
sim's plant link); this module fits them to pymavlink's codec, which signs what the links send.
"""

from __future__ import annotations

from mavwire.signing import LinkSigning, SigningKey, load_key

__all__ = ["LinkSigning", "SigningKey", "apply", "load_key"]  # the checker's names, for the links


def apply(codec, signing: LinkSigning | None) -> None:
    """Make a pymavlink codec sign what it packs with ``signing``'s key and timestamp, and leave the
    checking of what it parses to :meth:`LinkSigning.accept` (pymavlink would record a stream's
    timestamp before verifying the signature, so a forged frame could block a real stream)."""
    if signing is None:
        return
    codec.signing.secret_key = signing.key.secret
    codec.signing.link_id = signing.link_id & 0xFF
    codec.signing.timestamp = signing.timestamp
    codec.signing.sign_outgoing = True
    # parsed frames are checked by LinkSigning.accept; pymavlink's own check accepts every frame
    codec.signing.allow_unsigned_callback = lambda _codec, _msg_id: True
    codec.check_signature = lambda _buf, _system, _component: True
