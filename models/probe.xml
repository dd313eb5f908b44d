<mujoco model="probe"><worldbody/></mujoco>
