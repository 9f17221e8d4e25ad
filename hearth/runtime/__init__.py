"""The service runtime: typed config, logging, liveliness, health, clean shutdown, discovery.

    from hearth.runtime import Service, ServiceConfig, option, run_service
"""

from hearth.runtime.config import ConfigError, ServiceConfig, add_flags, flags_from, load, option
from hearth.runtime.logs import setup_logging
from hearth.runtime.service import Service, ServiceRunner, resolve_path, run_service

__all__ = ["ConfigError", "Service", "ServiceConfig", "ServiceRunner", "add_flags", "flags_from", "load",
           "option", "resolve_path", "run_service", "setup_logging"]
