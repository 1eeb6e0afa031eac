# vehicles: quadrotor parameters, rotor model, mixer, failures, sensors and
# inner-loop glue. Depends on engine and controllers.
add_library(raven_vehicles STATIC quadrotor_params.cpp rotor.cpp aero.cpp quadrotor.cpp failures.cpp inner_loop.cpp gain_rule.cpp propwash.cpp dynamics.cpp relaxed_hover.cpp ftc.cpp)
raven_library(raven_vehicles)
target_link_libraries(raven_vehicles PUBLIC raven_engine)
if(TARGET raven_controllers)
  target_link_libraries(raven_vehicles PUBLIC raven_controllers)
endif()
