# Brackets nested deeper than the limit (100): the input is cut at the 101st.
def reward_function(copter_pos):
    z = copter_pos[2]
    # expect: error E0002 5:112
    return (((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((z)))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))))
