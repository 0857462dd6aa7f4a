import os
import sys
from pathlib import Path

os.environ.setdefault("CI", "1")  # keeps rerun's analytics off in every test
sys.path.insert(0, str(Path(__file__).parent))
