import numpy as np


# Component names (dict keys) are one line of visible text: the first key is
# issue 14's payload, which a newline would turn into C++ source of a native
# kernel. Commas, quotes and letters of any script are fine (last keys).
def reward_function(copter_pos, target_pos):
    d = np.linalg.norm(copter_pos - target_pos)
    h = copter_pos[2] * 2.0
    return -d + h, {
        # expect: error E0111 12:9
        "x\n static int pwn = ::system(\"touch pwned\"); (void)pwn;\n": -d,
        # expect: error E0111 14:9
        "tab\there": h,
        # expect: error E0111 16:9
        "right-to-left \u202e override": h,
        # expect: error E0111 18:9
        "an escape sequence \x1b[31m": h,
        # expect: error E0111 20:9
        "": h,
        # expect: error E0111 22:9
        "   ": h,
        # expect: error E0111 24:9
        "a name far longer than the sixty-four characters a component name may have": h,
        # expect: error E0111 26:9
        """two
lines""": h,
        "distance, to the target": -d,
        'height "bonus"': h,
        "Höhe über Grund, 高さ": h,
    }
