import numpy as np

# expect: error E0107 1:1
