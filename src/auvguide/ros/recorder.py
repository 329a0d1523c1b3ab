"""A bag recorder node: every topic of the graph, serialized as received, into a ROS 2 bag (mcap).

``rclpy`` subscriptions with ``raw=True`` deliver the CDR bytes the middleware received; they are
written unchanged with the ``rosbags`` writer (timestamps: receive time, ns since the epoch), so
``ros2 bag``, ``rosbags`` and ``auvguide analyze`` read them. The bag is written to
``<bag>.partial`` and renamed to ``<bag>`` when closed: a bag directory is complete or absent.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from rclpy.node import Node
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from auvguide.core.errors import ConfigError
from auvguide.ros.common import QOS, TOPIC_TYPES


def _msg_class(type_name: str):
    pkg, _, name = type_name.split("/")
    import importlib

    return getattr(importlib.import_module(f"{pkg}.msg"), name)


class BagRecorder(Node):
    """Subscribes ``topics`` (name -> ``pkg/msg/Type``; default every topic of the graph) and writes them."""

    def __init__(self, bag: str | Path, topics: dict | None = None, *, context=None, name: str = "auvguide_recorder"):
        self.bag = Path(bag)
        if self.bag.exists():
            raise ConfigError("--bag", f"{self.bag} already exists (a bag is never written over)")
        self.partial = self.bag.with_name(self.bag.name + ".partial")
        if self.partial.exists():
            raise ConfigError("--bag", f"{self.partial} exists (left by an interrupted recording: remove it)")
        super().__init__(name, context=context)
        self.topics = dict(TOPIC_TYPES if topics is None else topics)
        store = get_typestore(Stores.ROS2_KILTED)
        self.writer = Writer(self.partial, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.counts = {t: 0 for t in self.topics}
        self._conns = {}
        for topic, type_name in self.topics.items():
            self._conns[topic] = self.writer.add_connection(f"/{topic}", type_name, typestore=store)
            self.create_subscription(_msg_class(type_name), topic, lambda data, t=topic: self._on(t, data), QOS,
                                     raw=True)
        self.closed = False

    def _on(self, topic: str, data: bytes) -> None:
        if self.closed:
            return
        self.writer.write(self._conns[topic], time.time_ns(), data)
        self.counts[topic] += 1

    def close(self) -> Path:
        """Close the bag and move it into place; returns its path."""
        if not self.closed:
            self.closed = True
            self.writer.close()
            os.replace(self.partial, self.bag)
        return self.bag
