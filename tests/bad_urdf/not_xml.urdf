<robot name="x"><link name="base"></robot>
