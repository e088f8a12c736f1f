<?xml version="1.0" encoding="UTF-8"?>
<fcd-export>
<timestep time="0.00">
        <vehicle id="f4_car.0" x="15.61634647" y="58.41075681" angle="90.00" type="car" speed="22.66" pos="4.60" lane="WC_0" slope="0.00"/>
    </timestep>
<timestep time="0.10">
        <vehicle id="f4_car.0" x="15.61638514" y="58.41075681" angle="90.00" type="car" speed="22.60" pos="6.86" lane="WC_0" slope="0.00"/>
    </timestep>
<timestep time="0.20">
        <vehicle id="f4_car.0" x="15.61642380" y="58.41075681" angle="90.00" type="car" speed="22.60" pos="9.12" lane="WC_0" slope="0.00"/>
    </timestep>
</fcd-export>
