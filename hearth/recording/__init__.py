"""MCAP recording for Hearth: write (SessionWriter/McapFileWriter), read (Recording), check
(verify) and salvage (recover) protobuf recordings that Foxglove/Lichtblick can open."""

from hearth.recording.reader import RecordedMessage, Recording
from hearth.recording.recover import RecoverReport, recover
from hearth.recording.session import SessionInfo
from hearth.recording.verify import VerifyReport, verify
from hearth.recording.writer import McapFileWriter, SessionWriter, WriterConfig

__all__ = [
    "McapFileWriter",
    "RecordedMessage",
    "Recording",
    "RecoverReport",
    "SessionInfo",
    "SessionWriter",
    "VerifyReport",
    "WriterConfig",
    "recover",
    "verify",
]
