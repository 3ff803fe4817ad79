//! Writing recordings in the x-io CSV layout (owned by the simulator work).
