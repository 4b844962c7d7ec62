"""The campaign's results on disk: append-only Parquet parts, one per finished batch.

    DIR/campaign.json        the spec the rows were made with (to see when it changes)
    DIR/rows/part-*.parquet  the rows, one file per finished batch
    DIR/runs.parquet         all rows in one table, rewritten by each report (derived)

A part is written to a temporary name and renamed (os.replace), so it is whole or absent:
a campaign killed at any moment keeps every batch that finished. Parts are only added,
except when the spec changed: then each part is rewritten without the rows that no longer
belong to the campaign (and with their pass/fail re-read under the new criteria).

One campaign writes a directory at a time: `open` takes an exclusive lock on DIR/.lock
(flock, which the system drops when its holder exits, so a killed campaign leaves none),
and a second one is refused naming the first's process. Two drivers would each fly the
runs missing when they started, and write their rows twice.
"""

import fcntl
import json
import os
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from auv_msgs_py.core.params import ConfigError

PARTS = "rows"
TEMPORARY_SUFFIX = ".tmp"
LOCK = ".lock"


class StoreBusy(ConfigError):
    """Another campaign is writing the directory (its process holds the store's lock)."""


class ResultStore:
    def __init__(self, directory):
        self.directory = Path(directory)
        self.parts = self.directory / PARTS
        self._lock = None               # the open lock file while this store writes

    def open(self):
        """Create the directories and take the store's lock; then remove the temporary files a killed
        campaign may have left (with the lock: never another campaign's part being written).

        Raises
        ------
        StoreBusy
            Naming the directory and the process that holds it.
        """
        self.parts.mkdir(parents=True, exist_ok=True)
        lock = open(self.directory / LOCK, "a+")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.seek(0)
            holder = lock.read().strip() or "another process"
            lock.close()
            raise StoreBusy(f"--out {self.directory}: another campaign ({holder}) is writing it; wait for it to "
                            "end, or give another --out") from None
        lock.seek(0)
        lock.truncate()
        lock.write(f"pid {os.getpid()}\n")
        lock.flush()
        self._lock = lock
        for leftover in self.parts.glob(f"*{TEMPORARY_SUFFIX}"):
            leftover.unlink()

    def close(self):
        """Release the store's lock (exiting does too)."""
        if self._lock is not None:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()
            self._lock = None

    def __enter__(self):
        self.open()
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def part_files(self):
        return sorted(self.parts.glob("part-*.parquet")) if self.parts.is_dir() else []

    def read_parts(self):
        """[(part file, [row, ...]), ...]"""
        return [(path, pq.read_table(path).to_pylist()) for path in self.part_files()]

    def rows(self):
        return [row for _, rows in self.read_parts() for row in rows]

    @staticmethod
    def _write(rows, path):
        # Every column of every row: pyarrow takes the columns from the first row alone, and a table of
        # old and new rows (made before and after rows carried their environment) must keep the new ones.
        columns = list(dict.fromkeys(key for row in rows for key in row))
        temporary = path.with_name(path.name + TEMPORARY_SUFFIX)
        pq.write_table(pa.Table.from_pylist([{key: row.get(key) for key in columns} for row in rows]), temporary)
        os.replace(temporary, path)

    def append(self, rows):
        """Write a finished batch as a new part, atomically."""
        path = self.parts / f"part-{uuid.uuid4().hex}.parquet"
        self._write(rows, path)
        return path

    def replace_part(self, path, rows):
        """Rewrite a part with `rows` (removed when empty), atomically."""
        if rows:
            self._write(rows, path)
        else:
            path.unlink()

    def write_table(self, rows, name="runs.parquet"):
        self._write(rows, self.directory / name)

    def recorded_spec(self):
        path = self.directory / "campaign.json"
        return json.loads(path.read_text()) if path.is_file() else None

    def record_spec(self, spec_data):
        path = self.directory / "campaign.json"
        temporary = path.with_name(path.name + TEMPORARY_SUFFIX)
        temporary.write_text(json.dumps(spec_data, indent=2, sort_keys=True) + "\n")
        os.replace(temporary, path)
