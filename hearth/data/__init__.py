"""HOMER+ data: household and day types, loaders, importers, the routine generator."""

from .homer import (day_from_dict, day_paths, day_to_dict, household_folders, household_from_dict,
                    household_to_dict, load_day, load_days, load_household)
from .original import data_folders, load_folder, load_original
from .types import IDLE, UNKNOWN, DataError, Day, Household, Node

__all__ = ["IDLE", "UNKNOWN", "DataError", "Day", "Household", "Node", "data_folders", "day_from_dict",
           "day_paths", "day_to_dict", "household_folders", "household_from_dict", "household_to_dict",
           "load_day", "load_days", "load_folder", "load_household", "load_original"]
