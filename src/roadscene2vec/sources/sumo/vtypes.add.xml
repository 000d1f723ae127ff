<?xml version="1.0" encoding="UTF-8"?>
<!-- Vehicle and pedestrian types of roadscene2vec's SUMO scenarios. Sizes [m] per vClass are what
     the recorded actors carry (Actor.size_m = length, width, height). Krauss car following with
     a time headway tau of 1.4 s for ordinary drivers; the ego drives without dawdling (sigma 0). -->
<additional>
    <vType id="ego" vClass="passenger" length="4.6" width="1.9" height="1.5" minGap="2.5"
           accel="2.6" decel="4.5" emergencyDecel="9" sigma="0" tau="1.4" speedFactor="1.0" color="1,0,0"/>
    <vType id="car" vClass="passenger" length="4.5" width="1.8" height="1.5" minGap="2.5"
           accel="2.6" decel="4.5" emergencyDecel="9" sigma="0.3" tau="1.4" speedFactor="normc(1,0.08,0.8,1.2)"/>
    <vType id="van" vClass="delivery" length="5.6" width="2.0" height="2.4" minGap="2.5"
           accel="2.0" decel="4.5" emergencyDecel="9" sigma="0.3" tau="1.5" speedFactor="normc(0.95,0.05,0.8,1.1)"/>
    <vType id="truck" vClass="truck" length="12.0" width="2.5" height="3.6" minGap="3.0"
           accel="1.2" decel="4.0" emergencyDecel="7" sigma="0.3" tau="1.6" maxSpeed="25" speedFactor="normc(0.9,0.04,0.8,1.0)"/>
    <vType id="bus" vClass="bus" length="12.0" width="2.55" height="3.2" minGap="3.0"
           accel="1.2" decel="4.0" emergencyDecel="7" sigma="0.3" tau="1.6" maxSpeed="25" speedFactor="normc(0.9,0.04,0.8,1.0)"/>
    <vType id="motorcycle" vClass="motorcycle" length="2.2" width="0.9" height="1.5" minGap="2.0"
           accel="4.0" decel="6.0" emergencyDecel="9" sigma="0.3" tau="1.2" speedFactor="normc(1.05,0.08,0.85,1.25)"/>
    <vType id="bicycle" vClass="bicycle" length="1.8" width="0.65" height="1.7" minGap="1.0"
           accel="1.2" decel="3.0" emergencyDecel="7" sigma="0.3" tau="1.2" maxSpeed="7" speedFactor="normc(1,0.1,0.7,1.3)"/>
    <vType id="parked" vClass="custom1" length="4.5" width="1.8" height="1.5" minGap="1.0"
           accel="2.6" decel="4.5" emergencyDecel="9" sigma="0"/>
    <vType id="pedestrian" vClass="pedestrian" length="0.3" width="0.5" height="1.75" minGap="0.25"
           speedFactor="normc(1,0.1,0.7,1.3)"/>
</additional>
